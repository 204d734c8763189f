"""The on-policy layer: what every PPO learner of fdo shares (continuous worlds).

`OnPolicyTrainer` sits between the loop of `fdo.agents.base` and the two PPO learners, the
options' (`fdo.agents.options.ppo.trainer.PPOTrainer`) and the formula baselines'
(`fdo.agents.formula.ppo`): Box actions, a Gaussian that explores (no epsilon), an update once
a rollout is full (`fdo.agents.on_policy.rollout`); GAE in `fdo.agents.on_policy.gae`, the
update, written once, in `fdo.agents.on_policy.ppo`. What differs between the
learners (which rows a rollout gives, how GAE is bootstrapped, the multi-step V's extra
regression) stays in their own files.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from fdo.agents.base import BaseTrainer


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

    def progress_extra(self) -> dict:
        keys = ("policy_loss", "entropy", "approx_kl", "clip_fraction", "hindsight_rows")
        return {k: round(float(self.last_update.get(k, float("nan"))), 6) for k in keys}


__all__ = ["OnPolicyTrainer"]
