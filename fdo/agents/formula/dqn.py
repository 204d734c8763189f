"""Training of the formula-conditioned baselines GCN-LTL and GRU-LTL in the grid worlds (paper
A.4, A.12): a DQN ``Q(s, a; phi)`` on the task MDP of ``fdo.agents.formula.tasks``, trained with
the option agent's perception, MLP, DQN hyperparameters, epsilon schedule and update intervals
(A.12: "the same RL algorithms ... and hyperparameters"; the off-policy layer,
``fdo.agents.off_policy.layer``):

  act          epsilon-greedy on Q(s, .; phi)
  update       every ``q_update_every`` env steps, one minibatch through the DQN target
               r + gamma * (1 - terminal) * max_a' Q^-(s', a'; phi'); lagged copy synced every
               ``target_update_every`` env steps
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from fdo.agents.formula.agent import FormulaAgent
from fdo.agents.formula.tasks import TASK_STREAM, FormulaTasks
from fdo.agents.off_policy.layer import OffPolicyTrainer
from fdo.agents.off_policy.replay import FormulaReplay


class FormulaTrainer(FormulaTasks, OffPolicyTrainer):
    """A DQN on the task MDP, conditioned on the task formula (GCN-LTL, GRU-LTL)."""

    def make_agent(self) -> FormulaAgent:
        w = self.world
        return FormulaAgent(self.config, w.observation_shape, self.n_actions, w.propositions)

    def make_buffer(self) -> FormulaReplay:
        w = self.world
        return FormulaReplay(
            self.config.dqn.buffer_size,
            w.observation_shape,
            packed=w.binary_observations,
            dtype=self.obs_dtype,
        )

    def record_step(self, labels: np.ndarray, t: np.ndarray):
        success, terminal = super().record_step(labels, t)
        return success, terminal | self.world_failures()  # a failed world ends the task

    def store_episode(self, b: int, n: int, success: bool, terminal: bool) -> None:
        ends = np.zeros(n, dtype=bool)
        ends[-1] = terminal  # a time-out bootstraps; true / false do not
        self.buffer.add(
            self.ep_obs[b, : n + 1],
            self.ep_phi[b],
            self.ep_actions[b, :n],
            self.ep_rewards[b, :n],
            ends,
        )

    # ------------------------------------------------------------------ DQN updates
    def update(self) -> None:
        c, agent = self.config, self.agent
        batch = self.buffer.sample(c.dqn.batch_size, self.rng)
        obs = self.tensor(batch["obs"])
        next_obs = self.tensor(batch["next_obs"])
        rewards = self.tensor(batch["rewards"])
        live = 1.0 - self.tensor(batch["terminal"]).float()
        with torch.no_grad():
            next_q = agent.q_target(next_obs, batch["next_formulas"])
            if c.dqn.double_q:
                best = agent.q(next_obs, batch["next_formulas"]).argmax(1, keepdim=True)
                next_v = next_q.gather(1, best).squeeze(1)
            else:
                next_v = next_q.max(1).values
            target = rewards + c.gamma * live * next_v
        actions = self.tensor(batch["actions"])[:, None]
        q = agent.q(obs, batch["formulas"]).gather(1, actions).squeeze(1)
        loss = F.smooth_l1_loss(q, target)
        self.stats.critic_loss = float(loss.detach())
        self.optimizer_step(loss)


__all__ = ["TASK_STREAM", "FormulaTrainer"]
