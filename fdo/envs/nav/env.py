"""The Gymnasium face of the Navigation world: the same code with ``num_envs = 1``."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from fdo.envs.nav.layout import NavLayout
from fdo.envs.nav.world import BatchedNavWorld


class NavEnv(gym.Env):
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

    def __init__(self, render_mode: str | None = None, **world_kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.world = BatchedNavWorld(num_envs=1, **world_kwargs)
        self.propositions = self.world.propositions
        self.observation_space = self.world.observation_space
        self.action_space = self.world.action_space

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        # Share the generator so that a seed gives the same layout as env 0 of a batch.
        self.world.rng = self.np_random
        layout: NavLayout | None = (options or {}).get("layout")
        obs = self.world.reset(layouts=None if layout is None else [layout])
        return obs[0], self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape}, got {action.shape}"
            )
        obs, _ = self.world.step(action[None])
        info = self._info()
        return obs[0], 0.0, info["out_of_bounds"], False, info

    def _info(self) -> dict[str, Any]:
        return {
            "propositions": self.world.symbols(0),
            "out_of_bounds": bool(self.world.failed()[0]),
        }

    def render(self) -> np.ndarray | str | None:
        if self.render_mode == "rgb_array":
            return self.world.render_rgb(0)
        if self.render_mode == "ansi":
            return self.world.render_ansi(0)
        return None

    def close(self) -> None:
        self.world.close()
