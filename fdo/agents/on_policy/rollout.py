"""The memory of the PPO learner: one rollout of ``T`` steps of ``B`` worlds, and the episodes
finished since the last update (for the multi-step value's eq. 2 targets and for HER).

Everything is NumPy in memory and tensors in a checkpoint (``state_dict``), so a run resumed in
the middle of a rollout continues bit-identically.
"""

from __future__ import annotations

import numpy as np
import torch

from fdo.agents.base import to_tensor

EPISODE_FIELDS = (
    "obs",  # (n + 1, D) s_0 .. s_n
    "actions",  # (n, A)
    "logp",  # (n,) the behaviour's log-probability of each action (under the episode's own xi)
    "sequences",  # (n, W) the remaining sequence at each step under the stored xi
    "rewards",  # (n,)
    "beta",  # (n,) xi_t[0] reached at s_{t+1}
    "boot_offset",  # (n,) eq. 2: steps to the state where xi_t[0] is reached
    "has_boot",  # (n,)
    "mc_sub",  # (n,) eq. 2: V_MC(t, t')
    "mc_end",  # (n,) eq. 2: V_MC(t, T)
)


class Rollout:
    """Step ``t`` of every world: what the policy saw and did (``obs``, ``seq``, ``actions``,
    ``logp``, ``value`` = V_g(s_t; xi_t)) and what followed (``next_obs`` before any reset,
    ``reward``, ``beta``: xi_t[0] reached at s_{t+1}, ``last``: it was the last subgoal,
    ``truncated``: the episode hit the step limit)."""

    def __init__(self, steps: int, num_envs: int, obs_dim: int, action_dim: int, width: int):
        T, B = steps, num_envs
        self.steps, self.num_envs = T, B
        self.arrays = {
            "obs": np.zeros((T, B, obs_dim), np.float32),
            "next_obs": np.zeros((T, B, obs_dim), np.float32),
            "actions": np.zeros((T, B, action_dim), np.float32),
            "logp": np.zeros((T, B), np.float32),
            "value": np.zeros((T, B), np.float32),
            "seq": np.zeros((T, B, width), np.int64),
            "reward": np.zeros((T, B), np.float32),
            "beta": np.zeros((T, B), bool),
            "last": np.zeros((T, B), bool),
            "truncated": np.zeros((T, B), bool),
        }
        self.t = 0
        self.episodes: list[dict] = []  # finished since the last update, see EPISODE_FIELDS

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def __len__(self) -> int:
        return self.t * self.num_envs

    @property
    def full(self) -> bool:
        return self.t == self.steps

    def clear(self) -> None:
        self.t = 0
        self.episodes = []

    def state_dict(self) -> dict:
        return {
            "t": self.t,
            "arrays": {k: to_tensor(v[: self.t]) for k, v in self.arrays.items()},
            "episodes": [
                {**{k: to_tensor(e[k]) for k in EPISODE_FIELDS}, "her": bool(e["her"])}
                for e in self.episodes
            ],
        }

    def load_state_dict(self, state: dict) -> None:
        self.t = int(state["t"])
        for k, v in self.arrays.items():
            v[: self.t] = state["arrays"][k].numpy()
        self.episodes = [
            {**{k: e[k].numpy().copy() for k in EPISODE_FIELDS}, "her": bool(e["her"])}
            for e in state["episodes"]
        ]


def stack_episodes(episodes: list[dict]) -> dict[str, np.ndarray]:
    """The per-step fields of ``episodes`` laid end to end, one row per step: ``obs`` s_t,
    ``next_obs`` s_{t+1}, ``boot_obs`` s_{t'} (where xi_t[0] is reached; s_t if never), and
    ``lengths``, the episodes' lengths."""
    keys = [k for k in EPISODE_FIELDS if k != "obs"]
    out = {k: np.concatenate([e[k] for e in episodes]) for k in keys}
    out["obs"] = np.concatenate([e["obs"][:-1] for e in episodes])
    out["next_obs"] = np.concatenate([e["obs"][1:] for e in episodes])
    out["boot_obs"] = np.concatenate(
        [e["obs"][np.arange(len(e["rewards"])) + e["boot_offset"]] for e in episodes]
    )
    out["lengths"] = np.array([len(e["rewards"]) for e in episodes], dtype=np.int64)
    return out


def as_tensor(x: np.ndarray, device: torch.device | None = None) -> torch.Tensor:
    """Rows of the rollout as a tensor on ``device`` (None: the CPU, the array itself)."""
    t = torch.from_numpy(np.ascontiguousarray(x))
    return t if device is None else t.to(device)
