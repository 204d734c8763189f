"""Replay buffer of whole episodes (Algorithm 1, line 30), stored once per frame.

Episodes are written contiguously into one ring: an episode of n transitions takes n + 1 rows,
row ``i`` holding frame ``s_i``; the last row holds only the final frame and is never sampled.
So ``s_{t+1}`` is row ``i + 1`` and the state that reaches the current subgoal is row
``i + boot_offset``: observations are kept once, not twice (half the memory of (s, s') pairs).
Rows of an episode are overwritten oldest first, so a live row only points at live rows.
"""

from __future__ import annotations

import numpy as np

from fdo.agents.episode import Rows


class EpisodeReplay:
    def __init__(self, capacity: int, obs_shape: tuple[int, ...], seq_len: int, pad: int):
        self.capacity = capacity
        self.frames = np.zeros((capacity, *obs_shape), dtype=np.uint8)
        self.actions = np.zeros(capacity, dtype=np.int64)
        self.rewards = np.zeros(capacity, dtype=np.float32)
        self.sequences = np.full((capacity, seq_len), pad, dtype=np.int64)
        self.beta = np.zeros(capacity, dtype=np.float32)
        self.boot_offset = np.zeros(capacity, dtype=np.int64)
        self.has_boot = np.zeros(capacity, dtype=bool)
        self.mc_sub = np.zeros(capacity, dtype=np.float32)
        self.mc_end = np.zeros(capacity, dtype=np.float32)
        self.valid = np.zeros(capacity, dtype=bool)
        self.pos = 0
        self.size = 0
        self.transitions = 0  # transitions ever stored

    def add(self, frames: np.ndarray, rows: Rows) -> None:
        """Store an episode: ``frames`` are s_0 .. s_n, ``rows`` its n transitions."""
        n = len(rows.actions)
        if n == 0:
            return
        if n + 1 > self.capacity:
            raise ValueError(f"episode of {n} steps does not fit a buffer of {self.capacity}")
        idx = (self.pos + np.arange(n + 1)) % self.capacity
        self.frames[idx] = frames[: n + 1]
        t = idx[:n]
        self.actions[t] = rows.actions
        self.rewards[t] = rows.rewards
        self.sequences[t] = rows.sequences
        self.beta[t] = rows.beta
        self.boot_offset[t] = rows.boot_offset
        self.has_boot[t] = rows.has_boot
        self.mc_sub[t] = rows.mc_sub
        self.mc_end[t] = rows.mc_end
        self.valid[t] = True
        self.valid[idx[n]] = False
        self.pos = int((self.pos + n + 1) % self.capacity)
        self.size = min(self.capacity, self.size + n + 1)
        self.transitions += n

    def sample(self, batch: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        idx = rng.integers(0, self.size, size=batch)
        bad = ~self.valid[idx]
        while bad.any():  # the end-of-episode rows are a small fraction: redraw them
            idx[bad] = rng.integers(0, self.size, size=int(bad.sum()))
            bad = ~self.valid[idx]
        nxt = (idx + 1) % self.capacity
        boot = (idx + self.boot_offset[idx]) % self.capacity
        return dict(
            obs=self.frames[idx],
            next_obs=self.frames[nxt],
            boot_obs=self.frames[boot],
            actions=self.actions[idx],
            rewards=self.rewards[idx],
            sequences=self.sequences[idx],
            beta=self.beta[idx],
            boot_offset=self.boot_offset[idx],
            has_boot=self.has_boot[idx],
            mc_sub=self.mc_sub[idx],
            mc_end=self.mc_end[idx],
        )

    def __len__(self) -> int:
        return int(self.valid[: self.size].sum())
