"""The on-policy layer: what every PPO learner of fdo shares (continuous worlds).

`OnPolicyTrainer` sits between the loop of `fdo.agents.base` and the two PPO learners, the
options' (`fdo.agents.ppo.trainer.PPOTrainer`) and the formula baselines'
(`fdo.agents.formula.ppo`): Box actions, a Gaussian that explores (no epsilon), an update once
a rollout is full (`fdo.agents.rollout`), and PPO's loss on one minibatch, written once
(`ppo_step`; GAE and the surrogate in `fdo.agents.ppo_targets`). What differs between the
learners (which rows a rollout gives, how GAE is bootstrapped, the multi-step V's extra
regression) stays in their own files.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from fdo.agents.base import BaseTrainer
from fdo.agents.ppo_targets import clipped_surrogate, normalise, update_stats


class OnPolicyTrainer(BaseTrainer):
    obs_dtype = np.float32
    action_dtype = np.float32
    last_update: dict

    def action_size(self) -> int:
        space = self.world.action_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError(f"the PPO learner needs a Box of actions; this world's are {space}")
        self.action_shape = tuple(space.shape)
        return int(space.shape[0])

    def parameters(self) -> list[torch.nn.Parameter]:
        return list(self.agent.parameters())  # every net of the agent, one optimiser

    def ready(self) -> bool:
        return self.buffer.full  # a whole rollout

    def world_action(self, actions: np.ndarray) -> np.ndarray:
        return self.agent.to_world(actions)  # the Gaussian sample clipped, or squashed by tanh

    def ppo_step(
        self,
        logp: torch.Tensor,
        entropy: torch.Tensor,
        value: torch.Tensor,
        rows: dict,
        extra_loss: torch.Tensor | None = None,
    ) -> None:
        """PPO's loss on one minibatch and one Adam step on it (CleanRL's update block):
        the clipped surrogate on per-minibatch normalised advantages (each row weighted, 1 for
        on-policy rows), the critic's regression to the GAE return, the entropy bonus, and
        ``extra_loss`` (the multi-step V's regression), weighted like the critic's.
        ``rows``: the minibatch's ``logp`` (at collection), ``adv``, ``ret`` and ``weight``."""
        c = self.config
        advantages = normalise(rows["adv"])
        policy_loss, kl, clipped = clipped_surrogate(
            logp, rows["logp"], advantages, rows["weight"], c.ppo.clip_eps
        )
        critic_loss = 0.5 * (value - rows["ret"]).pow(2).mean()
        loss = policy_loss + c.ppo.vf_coef * critic_loss - c.ppo.ent_coef * entropy.mean()
        if extra_loss is not None:
            loss = loss + c.ppo.vf_coef * extra_loss
        self.optimizer_step(loss)
        self.stats.q_loss = float(critic_loss.detach())
        self.last_update.update(update_stats(policy_loss, entropy, kl, clipped))

    def progress_extra(self) -> dict:
        keys = ("policy_loss", "entropy", "approx_kl", "clip_fraction", "hindsight_rows")
        return {k: round(float(self.last_update.get(k, float("nan"))), 6) for k in keys}


__all__ = ["OnPolicyTrainer"]
