"""fdo: future-dependent options for zero-shot temporal-logic tasks.

Layers, lowest first (a layer never imports a higher one):
``logic`` -> ``envs`` -> ``nets`` -> ``agents`` -> ``planner`` -> ``evaluate`` / ``viz`` / ``cli``.
"""

__version__ = "0.1.0"
