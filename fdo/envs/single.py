"""The Gymnasium face of a batched world: the same code with ``num_envs = 1``."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from fdo.envs.grid.core import BatchedGridWorld


class OneWorldEnv(gym.Env):
    """One env of a batched world (``world_cls``) as a ``gymnasium.Env``: the construction, the
    reset (``options={"layout": layout}`` starts on a given layout) and the rendering that the
    grid and Navigation faces share; a face adds its spaces, ``step`` and ``_info``."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "ansi"], "render_fps": 4}
    world_cls: ClassVar[type]

    def __init__(self, render_mode: str | None = None, **world_kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.world = self.world_cls(num_envs=1, **world_kwargs)
        self.propositions = self.world.propositions
        self.single_label = getattr(self.world, "single_label", True)  # `TaskEnv` reads it
        self.observation_space, self.action_space = self._spaces()

    def _spaces(self) -> tuple[spaces.Space, spaces.Space]:
        return self.world.observation_space, self.world.action_space

    def _info(self) -> dict[str, Any]:
        """``propositions``: the frozenset that holds; in a bounded world (one with
        ``failed``: Navigation, FlatWorld) also ``out_of_bounds``, the agent left it."""
        info: dict[str, Any] = {"propositions": self.world.symbols(0)}
        failed = getattr(self.world, "failed", None)
        if failed is not None:
            info["out_of_bounds"] = bool(failed()[0])
        return info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        # Share the generator so that a seed gives the same layout as env 0 of a batch.
        self.world.rng = self.np_random
        layout = (options or {}).get("layout")
        obs = self.world.reset(layouts=None if layout is None else [layout])
        return obs[0], self._info()

    def render(self) -> np.ndarray | str | None:
        if self.render_mode == "rgb_array":
            return self.world.render_rgb(0)
        if self.render_mode == "ansi":
            return self.world.render_ansi(0)
        return None


class GridWorldEnv(OneWorldEnv):
    """One env of a `BatchedGridWorld` (``world_cls``) as a ``gymnasium.Env``.

    The world gives no reward (0.0) and never terminates; tasks and their rewards come from
    `fdo.envs.task.TaskEnv`, the time limit from the registered ``max_episode_steps``.
    ``info["propositions"]`` is the frozenset of letter names under the agent.
    ``reset(options={"layout": layout})`` starts on a given `Layout` instead of a random one.
    """

    world_cls: ClassVar[type[BatchedGridWorld]]

    def _spaces(self) -> tuple[spaces.Space, spaces.Space]:
        box = spaces.Box(0, 1, self.world.observation_shape, dtype=np.uint8)
        return box, spaces.Discrete(self.world.n_actions)

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r}; expected 0..{self.world.n_actions - 1}")
        obs, _ = self.world.step(np.array([action], dtype=np.int64))
        return obs[0], 0.0, False, False, self._info()
