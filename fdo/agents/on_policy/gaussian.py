"""What the two Gaussian agents of the continuous worlds share: the options'
(`fdo.agents.options.ppo.agent.PPOAgent`) and the formula baselines'
(`fdo.agents.formula.ppo_agent.FormulaPPOAgent`), both trained by the on-policy layer."""

from __future__ import annotations

import torch

from fdo.agents.export import AgentBase
from fdo.nets.continuous import to_world
from fdo.nets.device import as_device_tensor


class GaussianAgent(AgentBase):
    """Vector observations through one running normaliser (``self.norm``, built by the
    subclass), Gaussian samples reaching the world clipped or squashed, no lagged copies."""

    VECTOR_OBS = True
    norm: torch.nn.Module

    def features(self, obs) -> torch.Tensor:
        """The observations as the nets read them (normalised if ``obs_norm``), on the agent's
        device."""
        obs = as_tensor(obs, torch.float32, self.device)
        return self.norm(obs) if self.config.ppo.obs_norm else obs

    def to_world(self, u):
        """The world's actions of Gaussian samples ``u`` (``action_squash``: clip or tanh)."""
        return to_world(u, self.config.ppo.action_squash)

    def sync_targets(self) -> None:
        """No lagged copies: an on-policy update reads the nets as they were at collection."""


def as_tensor(x, dtype: torch.dtype, device: torch.device | None = None) -> torch.Tensor:
    """``x`` (NumPy or a tensor) as a tensor of ``dtype`` on ``device`` (None: the CPU)."""
    return as_device_tensor(x, device, dtype)


__all__ = ["GaussianAgent", "as_tensor"]
