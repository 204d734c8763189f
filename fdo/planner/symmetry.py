"""Test-time averaging of the critics over the symmetries of the grid (not in the paper).

In the grid worlds every move is the same in all four directions and a turned or mirrored layout
is as likely as the original, so the optimal ``Q_g(s, a; xi)`` equals ``Q_g(T s, T a; xi)`` and
``V(s; xi)`` equals ``V(T s; xi)`` for each of the 8 symmetries ``T`` of the square view
(`fdo.envs.grid.core.view_symmetries`). A learned critic satisfies this only up to its errors; the
mean over the 8 views is another estimate of the same values with a smaller error. One batched
forward pass of 8N rows replaces N.
"""

from __future__ import annotations

import numpy as np
import torch

from fdo.envs.grid.core import view_symmetries
from fdo.nets.device import as_device_tensor


def turned(obs: torch.Tensor, k: int, flip: bool) -> torch.Tensor:
    """The view under one symmetry: ``k`` quarter turns of the last two axes, then a mirror."""
    out = torch.rot90(obs, k, dims=(-2, -1))
    return torch.flip(out, dims=(-1,)) if flip else out


class SymmetricCritic:
    """The agent's ``q_values`` and ``sequence_value``, averaged over the 8 view symmetries; every
    other attribute is the agent's own."""

    def __init__(self, agent):
        self.agent = agent
        self.symmetries = view_symmetries()
        self._perms = torch.as_tensor(np.stack([p for _, _, p in self.symmetries]))

    def __getattr__(self, name):
        return getattr(self.agent, name)

    def _views(self, obs) -> torch.Tensor:
        # turned where the critic runs (a critic that names no device: the CPU)
        obs = as_device_tensor(obs, getattr(self.agent, "device", None))
        if obs.ndim != 4 or obs.shape[-1] != obs.shape[-2]:
            raise ValueError(f"symmetric critics need square image views, got {tuple(obs.shape)}")
        return torch.cat([turned(obs, k, flip) for k, flip, _ in self.symmetries])

    def _repeat(self, sequences) -> np.ndarray:
        return np.tile(np.asarray(sequences), (len(self.symmetries), 1))

    def q_values(self, obs, sequences, target: bool = False) -> torch.Tensor:
        n = len(sequences)
        q = self.agent.q_values(self._views(obs), self._repeat(sequences), target)
        q = q.reshape(len(self.symmetries), n, -1)
        # Q(s, a) ~ Q(T s, perm_T[a]): gather each view's values back into the original actions
        index = self._perms.to(q.device)[:, None, :].expand(-1, n, -1)
        return torch.gather(q, 2, index).mean(0)

    def sequence_value(self, obs, sequences, target: bool = False) -> torch.Tensor:
        n = len(sequences)
        v = self.agent.sequence_value(self._views(obs), self._repeat(sequences), target)
        return v.reshape(len(self.symmetries), n).mean(0)
