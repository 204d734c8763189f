"""The Gymnasium face of the Navigation world: the same code with ``num_envs = 1``."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from fdo.envs.nav.world import BatchedNavWorld
from fdo.envs.single import OneWorldEnv


class NavEnv(OneWorldEnv):
    """A MuJoCo robot (Safety Gym's Point or Car) on a plane of coloured circular zones.

    ## Description
    Each zone's colour is a proposition; it holds while the robot's centre is inside the zone
    (XY distance to its centre <= radius, the radius itself included). Zones never overlap, so
    at most one colour holds. Zones and robot are placed at random every episode (docs/nav.md).

    ## Action space
    `Box(-1, 1, (2,), float32)`. Point: forward force along its heading, turning velocity.
    Car: left and right wheel torques. Values outside [-1, 1] are clipped (as Safety Gym
    does); NaN or inf raises ValueError.

    ## Observation space
    `Box((D,), float32)`: the robot's sensors (magnetometer within ±0.5, velocities and
    accelerations within float32's range), one 16-bin pseudo-lidar per colour,
    and (with a boundary) four wall sensors; `world.observation_shape`, docs/nav.md.

    ## Rewards and episode end
    The world gives reward 0.0; tasks and their rewards come from the task layer. The episode
    terminates when the robot crosses the invisible boundary of a preset that has one
    (`info["out_of_bounds"]`, a failure); the time limit is the registered
    `max_episode_steps` (1000).

    ## Arguments
    Those of `BatchedNavWorld` (robot, colours, zones_per_colour, radius, walls, boundary,
    lidar_*), plus `render_mode` (`"rgb_array"` or `"ansi"`). `reset(options={"layout":
    layout})` starts on a given `NavLayout`.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "ansi"], "render_fps": 25}
    world_cls = BatchedNavWorld

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = np.asarray(action)  # its dtype checked by the world (no complex numbers)
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape}, got {action.shape}"
            )
        obs, _ = self.world.step(action[None])
        info = self._info()
        return obs[0], 0.0, info["out_of_bounds"], False, info

    def close(self) -> None:
        self.world.close()
