"""fdo: future-dependent options for zero-shot temporal-logic tasks.

Layers, lowest first (a layer never imports a higher one):
``logic`` -> ``envs`` -> ``nets`` -> ``agents`` -> ``planner`` -> ``evaluate`` / ``viz`` / ``cli``.

Importing ``fdo`` registers the worlds with Gymnasium, so ``gymnasium.make("fdo/Letter-v0")``
works after ``import fdo`` alone (``fdo.envs`` needs NumPy and Gymnasium only, no torch).

The Python recipe (`fdo.evaluate.solve`, imported on first use)::

    agent = fdo.load("checkpoints/letterworld.pt")
    episode = fdo.solve(agent, "ltl:F (a & F b)", seed=3)   # success, steps, positions, plans
"""

__version__ = "0.1.0"

import fdo.envs  # noqa: E402, F401  (registers every fdo/... id with Gymnasium)


def __getattr__(name: str):
    """``fdo.load``, ``fdo.solve`` and ``fdo.Episode``, imported (with torch) on first use."""
    if name in ("load", "solve", "Episode"):
        from fdo.evaluate import solve as recipe

        return getattr(recipe, name)
    raise AttributeError(f"module 'fdo' has no attribute {name!r}")
