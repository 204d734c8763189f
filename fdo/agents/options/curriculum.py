"""The training curriculum of A.10: level k trains subgoal sequences of length k, k = 1..K."""

from __future__ import annotations

from collections import deque

import numpy as np


class Curriculum:
    def __init__(self, max_level: int, threshold: float, window: int):
        self.max_level = max_level
        self.threshold = threshold
        self.window = window
        self.level = 1
        self.results: deque[bool] = deque(maxlen=window)
        self.history: list[tuple[int, int]] = []  # (episode count, new level)
        self.episodes = 0

    def record(self, success: bool) -> bool:
        """Count one finished episode of the current level; True if the level went up."""
        self.episodes += 1
        self.results.append(success)
        if (
            self.level < self.max_level
            and len(self.results) == self.window
            and self.success_rate >= self.threshold
        ):
            self.level += 1
            self.results.clear()
            self.history.append((self.episodes, self.level))
            return True
        return False

    @property
    def success_rate(self) -> float:
        return sum(self.results) / len(self.results) if self.results else 0.0

    def state_dict(self) -> dict:
        return {
            "level": self.level,
            "results": [bool(r) for r in self.results],
            "history": [list(h) for h in self.history],
            "episodes": self.episodes,
        }

    def load_state_dict(self, state: dict) -> None:
        self.level = int(state["level"])
        self.results = deque((bool(r) for r in state["results"]), maxlen=self.window)
        self.history = [tuple(h) for h in state["history"]]
        self.episodes = int(state["episodes"])


def choose_sequences(agent, obs: np.ndarray, candidates: np.ndarray, n_s: int) -> np.ndarray:
    """Algorithm 1, lines 9-10 with A.10's adversarial scheme: ``candidates`` holds ``n_s``
    sequences per start state in ``obs`` (rows grouped per state); the one with the lowest
    V(s_0; xi) is trained (the first when ``n_s`` is 1). Returns one row per state."""
    n = len(obs)
    pick = np.zeros(n, dtype=np.int64)
    if n_s > 1:
        values = agent.sequence_value(np.repeat(obs, n_s, axis=0), candidates).cpu().numpy()
        pick = values.reshape(n, n_s).argmin(1)
    return candidates.reshape(n, n_s, -1)[np.arange(n), pick]
