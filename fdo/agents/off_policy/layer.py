"""The off-policy layer: what every Q-learner of fdo shares (the DQN options of
``fdo.agents.options.dqn.trainer`` and the formula baselines of ``fdo.agents.formula.dqn``).

`OffPolicyTrainer` sits between the loop of `fdo.agents.base` and those learners: discrete
actions chosen epsilon-greedily on the online Q (Table 2's linear schedule), learning once the
replay is warm, one gradient step per ``q_update_every`` env steps, and the lagged copies
(Q^-, V^-) synced every ``target_update_every`` env steps.
"""

from __future__ import annotations

import abc

import gymnasium as gym
import numpy as np
import torch

from fdo.agents.base import BaseTrainer, crossed
from fdo.envs import BatchedWorld


def discrete_actions(world: BatchedWorld) -> int:
    """The number of actions of a world a Q-learner can act in (``Discrete`` actions only)."""
    space = world.action_space
    if not isinstance(space, gym.spaces.Discrete):
        raise ValueError(
            f"a Q-learning agent needs discrete actions; this world's are {space} "
            "(a continuous world needs an actor-critic learner)"
        )
    return int(space.n)


class OffPolicyTrainer(BaseTrainer):
    @property
    def obs_dtype(self):
        """How episodes and the replay keep observations: the grids' 0/1 planes as uint8,
        vectors (your own Gymnasium env, FlatWorld) as float32."""
        return np.float32 if len(self.world.observation_shape) == 1 else np.uint8

    def action_size(self) -> int:
        return discrete_actions(self.world)

    def world_failures(self) -> np.ndarray:
        """The envs whose world failed this step (``failed``: left a bounded world, or a user
        env ended on its own) before the episode limit, where a failure is just the limit: they
        end their episodes, as failures. None fail in a world without ``failed`` (the grids)."""
        failed = getattr(self.world, "failed", None)
        if failed is None:
            return np.zeros(self.config.num_envs, dtype=bool)
        return failed() & (self.ep_len < self.limit)

    def parameters(self) -> list[torch.nn.Parameter]:
        """Every online net of the agent: Q, and V where there is one (not the lagged copies)."""
        params = list(self.agent.q.parameters())
        if getattr(self.agent, "v", None) is not None:
            params += list(self.agent.v.parameters())
        return params

    def epsilon(self) -> float:
        """Linear decay from eps_init to eps_final over eps_fraction of the budget (Table 2)."""
        c = self.config
        frac = min(1.0, self.stats.env_steps / (c.dqn.eps_fraction * c.total_steps))
        return c.dqn.eps_init + frac * (c.dqn.eps_final - c.dqn.eps_init)

    @torch.no_grad()
    def act(self, obs: np.ndarray, conditions) -> np.ndarray:
        greedy = self.agent.q_values(obs, conditions).argmax(1).cpu().numpy()
        explore = self.rng.random(len(obs)) < self.epsilon()
        random = self.rng.integers(0, self.n_actions, size=len(obs))
        return np.where(explore, random, greedy)

    def ready(self) -> bool:
        """Once ``learning_starts`` env steps are done and the replay holds a minibatch."""
        c = self.config
        return (
            self.stats.env_steps >= c.dqn.learning_starts and len(self.buffer) >= c.dqn.batch_size
        )

    def run_updates(self, before: int) -> None:
        """The gradient steps due for the env steps (before, now], then the lagged copies'
        sync where a ``target_update_every`` boundary was crossed."""
        self.gradient_steps(before)
        if crossed(before, self.stats.env_steps, self.config.dqn.target_update_every):
            self.agent.sync_targets()

    def gradient_steps(self, before: int) -> None:
        """One `update` per ``q_update_every`` env steps."""
        for _ in range(crossed(before, self.stats.env_steps, self.config.dqn.q_update_every)):
            self.update()

    @abc.abstractmethod
    def update(self) -> None:
        """One gradient step on a replay minibatch (its loss through `optimizer_step`)."""


__all__ = ["OffPolicyTrainer", "discrete_actions"]
