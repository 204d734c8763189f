"""The training curriculum of A.10: level k trains subgoal sequences of length k, k = 1..K."""

from __future__ import annotations

from collections import deque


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
