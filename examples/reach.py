"""A small Gymnasium env of your own with continuous actions (docs/envs.md, "Your own world").

A point moves in the square [-1, 1]² by velocity commands (a ``Box(-0.1, 0.1, (2,))`` action: the
step it takes); three discs of radius 0.2 are labelled ``a``, ``b`` and ``c``, and a letter
holds while the point is inside its disc. It sees its position. The start is uniform outside the
discs (drawn from the reset seed). Importing this module registers ``Reach-v0`` (100 steps an
episode); Box actions train PPO options:

    export PYTHONPATH=examples
    fdo train --env reach:Reach-v0 --total-steps 200000 --out runs/reach
    fdo solve --checkpoint runs/reach/agent.pt --task "a ; b"
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

DISCS = {"a": (-0.6, 0.5), "b": (0.6, 0.5), "c": (0.0, -0.6)}
RADIUS = 0.2


class ReachEnv(gym.Env):
    """``propositions`` and ``info["propositions"]`` as fdo asks, with Box actions."""

    metadata = {"render_modes": ["ansi"], "render_fps": 10}
    propositions = ("a", "b", "c")

    def __init__(self, render_mode: str | None = None):
        self.render_mode = render_mode
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-0.1, 0.1, (2,), dtype=np.float32)
        self.pos = np.zeros(2)

    def _info(self) -> dict:
        inside = {n for n, c in DISCS.items() if np.hypot(*(self.pos - c)) < RADIUS}
        return {"propositions": inside}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)  # all randomness from the seed: fdo replays an episode by it
        self.pos = self.np_random.uniform(-1.0, 1.0, 2)
        while self._info()["propositions"]:
            self.pos = self.np_random.uniform(-1.0, 1.0, 2)
        return self.pos.astype(np.float32), self._info()

    def step(self, action):
        self.pos = np.clip(self.pos + np.clip(action, -0.1, 0.1), -1.0, 1.0)
        return self.pos.astype(np.float32), 0.0, False, False, self._info()

    def render(self):
        return f"point at ({self.pos[0]:+.2f}, {self.pos[1]:+.2f})"


gym.register("Reach-v0", entry_point=ReachEnv, max_episode_steps=100)
