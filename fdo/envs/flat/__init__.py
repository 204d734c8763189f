"""FlatWorld: DeepLTL's point in a square of nine overlapping coloured circles.

``fdo.envs.make_batch("flatworld", 64)`` builds a `BatchedFlatWorld`; ``gymnasium.make(
"fdo/FlatWorld-v0")`` its single env (`FlatEnv`). See docs/envs.md, "FlatWorld".
"""

from fdo.envs.flat.env import FlatEnv
from fdo.envs.flat.world import (
    ACTION_NAMES,
    ASSIGNMENTS,
    BOUND,
    CIRCLES,
    DIRECTIONS,
    PROPOSITIONS,
    STEP,
    BatchedFlatWorld,
    FlatLayout,
    label_masks,
)

__all__ = [
    "ACTION_NAMES",
    "ASSIGNMENTS",
    "BOUND",
    "CIRCLES",
    "DIRECTIONS",
    "PROPOSITIONS",
    "STEP",
    "BatchedFlatWorld",
    "FlatEnv",
    "FlatLayout",
    "label_masks",
]
