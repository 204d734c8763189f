"""fdo: future-dependent options for zero-shot temporal-logic tasks.

Layers, lowest first (a layer never imports a higher one):
``logic`` -> ``envs`` -> ``nets`` -> ``agents`` -> ``planner`` -> ``evaluate`` / ``viz`` / ``cli``.

Importing ``fdo`` registers the worlds with Gymnasium, so ``gymnasium.make("fdo/Letter-v0")``
works after ``import fdo`` alone (``fdo.envs`` needs NumPy and Gymnasium only, no torch).
"""

__version__ = "0.1.0"

import fdo.envs  # noqa: E402, F401  (registers every fdo/... id with Gymnasium)
