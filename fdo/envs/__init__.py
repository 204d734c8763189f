"""Grid worlds for temporal-logic tasks: batched NumPy worlds with a Gymnasium face.

``make_batch("fdo/Letter-v0", 64)`` builds a `BatchedGridWorld`; ``gymnasium.make`` builds the
single env of any id in `ENV_SPECS`; the continuous Navigation worlds (`ROBOT_SPECS`,
``make_batch("fdo/Nav1-Point-v0", 64)``) are in `fdo.envs.nav`. See docs/envs.md, docs/nav.md.
"""

from fdo.envs.grid.core import (
    ACTION_NAMES,
    DOWN,
    LEFT,
    RIGHT,
    UP,
    BatchedGridWorld,
    Layout,
    TabularModel,
)
from fdo.envs.grid.letter import BatchedLetterWorld, LetterEnv, letter_layout
from fdo.envs.grid.oracle import OracleResult, myopic_steps, optimal_steps, optimal_steps_batch
from fdo.envs.grid.room import BatchedRoomWorld, RoomEnv, room_layout
from fdo.envs.protocol import BatchedWorld, ContinuousWorld, ExactWorld, ReplayableWorld
from fdo.envs.registry import (
    ENV_ALIASES,
    ENV_SPECS,
    ROBOT_SPECS,
    action_kind,
    make_batch,
    register_envs,
    resolve_env_id,
    single_label,
)
from fdo.envs.task import TaskEnv, make_task_env

register_envs()

__all__ = [
    "ACTION_NAMES",
    "action_kind",
    "single_label",
    "DOWN",
    "ENV_SPECS",
    "LEFT",
    "ENV_ALIASES",
    "ROBOT_SPECS",
    "RIGHT",
    "UP",
    "BatchedGridWorld",
    "BatchedLetterWorld",
    "BatchedWorld",
    "ContinuousWorld",
    "ExactWorld",
    "ReplayableWorld",
    "BatchedRoomWorld",
    "Layout",
    "OracleResult",
    "TaskEnv",
    "make_task_env",
    "myopic_steps",
    "optimal_steps",
    "optimal_steps_batch",
    "LetterEnv",
    "TabularModel",
    "letter_layout",
    "make_batch",
    "register_envs",
    "resolve_env_id",
    "RoomEnv",
    "room_layout",
]
