"""Navigation: Safety Gym's Point and Car robots (MuJoCo) among coloured circular zones.

``fdo.envs.make_batch("fdo/Nav1-Point-v0", 64)`` builds a `BatchedNavWorld`; ``gymnasium.make``
builds its single env (`NavEnv`). `step_lower_bound` is the yardstick for a task's steps.
See docs/nav.md.
"""

from fdo.envs.nav.controllers import GoToZone, random_actions
from fdo.envs.nav.env import NavEnv
from fdo.envs.nav.layout import NavLayout, place_layout
from fdo.envs.nav.robots import CAR, POINT, ROBOTS, Robot
from fdo.envs.nav.world import BatchedNavWorld
from fdo.envs.nav.yardstick import step_lower_bound, touring_bounds

__all__ = [
    "CAR",
    "POINT",
    "ROBOTS",
    "BatchedNavWorld",
    "GoToZone",
    "NavEnv",
    "NavLayout",
    "Robot",
    "place_layout",
    "random_actions",
    "step_lower_bound",
    "touring_bounds",
]
