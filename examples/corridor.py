"""A small Gymnasium env of your own, trained and solved by fdo (docs/envs.md, "Your own world").

A corridor of 3 x 7 cells; three of them are labelled ``a``, ``b`` and ``c``::

    . . . . . . .
    a . . b . . c
    . . . . . . .

The agent starts on a random free cell (drawn from the reset seed), moves up, right, down or
left (into a wall: it stays), and sees its cell as a one-hot vector of 21 floats. A letter holds
while the agent stands on its cell. Importing this module registers ``Corridor-v0`` (50 steps an
episode), so that Gymnasium's ``"corridor:Corridor-v0"`` imports it and makes the env:

    export PYTHONPATH=examples
    fdo train --env corridor:Corridor-v0 --total-steps 60000 --out runs/corridor
    fdo solve --checkpoint runs/corridor/agent.pt --task "a ; b"
    fdo eval --checkpoint runs/corridor/agent.pt --tasks "a ; c ; b" --episodes 20
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

ROWS, COLS = 3, 7
LETTERS = {(1, 0): "a", (1, 3): "b", (1, 6): "c"}
MOVES = ((-1, 0), (0, 1), (1, 0), (0, -1))  # up, right, down, left
COLOURS = {"a": (220, 60, 60), "b": (60, 170, 60), "c": (60, 90, 220)}
CELL = 24  # pixels of a cell in the rgb_array picture


class CorridorEnv(gym.Env):
    """What fdo asks of an env: ``propositions`` (the names a task may use) and
    ``info["propositions"]`` (the names true in the state entered) on every reset and step."""

    metadata = {"render_modes": ["rgb_array", "ansi"], "render_fps": 4}
    propositions = ("a", "b", "c")

    def __init__(self, render_mode: str | None = None):
        self.render_mode = render_mode
        self.observation_space = gym.spaces.Box(0.0, 1.0, (ROWS * COLS,), dtype=np.float32)
        self.action_space = gym.spaces.Discrete(len(MOVES))
        self.pos = (0, 0)

    def _obs(self) -> np.ndarray:
        obs = np.zeros(ROWS * COLS, dtype=np.float32)
        obs[self.pos[0] * COLS + self.pos[1]] = 1.0
        return obs

    def _info(self) -> dict:
        letter = LETTERS.get(self.pos)
        return {"propositions": {letter} if letter else set()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)  # all randomness from the seed: fdo replays an episode by it
        free = [(r, c) for r in range(ROWS) for c in range(COLS) if (r, c) not in LETTERS]
        self.pos = free[int(self.np_random.integers(len(free)))]
        return self._obs(), self._info()

    def step(self, action):
        dr, dc = MOVES[int(action)]
        r, c = self.pos[0] + dr, self.pos[1] + dc
        if 0 <= r < ROWS and 0 <= c < COLS:
            self.pos = (r, c)
        # no reward of its own (the task pays it) and no end of its own (the time limit does)
        return self._obs(), 0.0, False, False, self._info()

    def render(self):
        if self.render_mode == "ansi":
            rows = []
            for r in range(ROWS):
                cells = [
                    "@" if (r, c) == self.pos else LETTERS.get((r, c), ".") for c in range(COLS)
                ]
                rows.append(" ".join(cells))
            return "\n".join(rows)
        if self.render_mode == "rgb_array":
            picture = np.full((ROWS * CELL, COLS * CELL, 3), 245, dtype=np.uint8)
            picture[::CELL], picture[:, ::CELL] = 200, 200  # grid lines
            for (r, c), letter in LETTERS.items():
                picture[r * CELL + 2 : (r + 1) * CELL - 1, c * CELL + 2 : (c + 1) * CELL - 1] = (
                    COLOURS[letter]
                )
            r, c = self.pos
            q = CELL // 4
            picture[r * CELL + q : (r + 1) * CELL - q, c * CELL + q : (c + 1) * CELL - q] = 30
            return picture
        return None


if "Corridor-v0" not in gym.registry:
    gym.register(
        id="Corridor-v0",
        entry_point=CorridorEnv,
        max_episode_steps=50,
        kwargs={"render_mode": "rgb_array"},  # GIFs of fdo solve --gif show the corridor
    )
