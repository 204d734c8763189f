"""Option training: Algorithm 1 of the paper (Appendix A.11), batched over many worlds.

Reads top-down like the listing. Each env of the batch runs its own episode:
  line 9-10   reset the world, draw N_S sequences of the current level, keep the lowest-valued
  line 14-19  act with the option of xi[0] conditioned on xi[1:]; switch when xi[0] is reached
  line 21-22  every few env steps: update Q by eq. 4-5 and V by eq. 2-3 from the replay buffer
  line 26-28  a failed episode is relabelled with a sequence it did satisfy (HER)
  line 30-31  the episode goes into the replay buffer
  line 5-7    the curriculum advances a level when the recent success rate reaches zeta
The listing in the paper is garbled; where we had to reconstruct, the comment says so. The loop
itself (stepping, bookkeeping, update schedule, optimiser step) is `fdo.agents.base`; the target
arithmetic is `fdo.agents.options.targets`.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from fdo.agents.base import crossed
from fdo.agents.off_policy.layer import OffPolicyTrainer
from fdo.agents.off_policy.replay import EpisodeReplay
from fdo.agents.options.dqn.agent import DQNAgent
from fdo.agents.options.episodes import OptionEpisodes
from fdo.agents.options.rows import episode_rows
from fdo.agents.options.targets import (
    clip_target,
    myopic_reward,
    no_value_continuation,
    q_target,
    return_bound,
    v_floor,
    v_target,
)


class DQNTrainer(OptionEpisodes, OffPolicyTrainer):
    """Algorithm 1: future-dependent options, their multi-step value, curriculum and HER."""

    def make_agent(self) -> DQNAgent:
        return self.build_agent(DQNAgent)

    def make_buffer(self) -> EpisodeReplay:
        w = self.world
        return EpisodeReplay(
            self.config.dqn.buffer_size,
            w.observation_shape,
            self.width,
            self.space.pad,
            packed=w.binary_observations,
            dtype=self.obs_dtype,
            dead_ends=hasattr(w, "failed"),
        )

    # ------------------------------------------------------------------ lines 9-19
    # the episode's sequence, the adversarial choice and the option switch: `OptionEpisodes`
    def record_step(self, labels: np.ndarray, t: np.ndarray):
        _, success = self.advance(labels, t)  # lines 17-18
        # an episode ends when its last subgoal is reached, or when its world fails
        return success, success | self.world_failures()

    # ------------------------------------------------------------------ lines 26-31
    def store_episode(self, b: int, n: int, success: bool, terminal: bool) -> None:
        c = self.config
        labels, actions = self.ep_labels[b, :n], self.ep_actions[b, :n]
        seq, _ = self.relabel(b, n, success)  # lines 26-28 (HER)
        failed = terminal and not success  # the world failed: it ends the episode
        rows = episode_rows(
            self.space, labels, actions, seq, c.gamma, c.step_cost, c.reward_final,
            fail_reward=c.failure_reward if failed else None,
        )  # fmt: skip
        # a failed world's last step has no future to bootstrap from (a relabelled sequence
        # done before that step ends the rows earlier)
        dead = failed and len(rows.actions) == n and not rows.success
        self.buffer.add(self.ep_obs[b, : len(rows.actions) + 1], rows, dead_end=dead)

    # ------------------------------------------------------------------ lines 21-22
    def gradient_steps(self, before: int) -> None:
        c, now = self.config, self.stats.env_steps
        n_q = crossed(before, now, c.dqn.q_update_every)
        n_v = crossed(before, now, c.dqn.v_update_every)
        for i in range(max(n_q, n_v)):
            self.update(with_q=i < n_q, with_v=i < n_v and c.has_value)

    def update(self, with_q: bool = True, with_v: bool = True) -> None:
        c, agent = self.config, self.agent
        batch = self.buffer.sample(c.dqn.batch_size, self.rng)
        obs = self.tensor(batch["obs"])
        seq = self.tensor(batch["sequences"])
        goal, future = seq[:, 0], seq[:, 1:]
        beta = self.tensor(batch["beta"])
        with torch.no_grad():  # every V^- of eq. 2 and eq. 4, in one pass of the lagged V
            v_at_subgoal, v_unreached, v_next = self._lagged_values(
                batch, obs, seq, future, beta, with_q and c.has_value, with_v
            )
        loss = torch.zeros((), device=self.device)
        if with_q:
            with torch.no_grad():
                target = self._q_target(batch, goal, future, beta, v_next)
            q = agent.q(obs, goal, future).gather(1, self.tensor(batch["actions"])[:, None])
            q_loss = F.smooth_l1_loss(q.squeeze(1), target)  # eq. 5
            loss = loss + q_loss
            self.stats.critic_loss = float(q_loss.detach())
        if with_v:
            m = c.v_batch_size
            with torch.no_grad():
                target_v = self._v_target(batch, obs[:m], seq[:m], v_at_subgoal, v_unreached)
            v_loss = F.smooth_l1_loss(agent.v(obs[:m], seq[:m]), target_v)  # eq. 3
            loss = loss + v_loss
            self.stats.v_loss = float(v_loss.detach())
        self.optimizer_step(loss)

    def _q_target(self, batch, goal, future, beta, v_next) -> torch.Tensor:
        """Eq. 4, with what each method pays at a reached subgoal, then the switches."""
        c = self.config
        rewards = self.tensor(batch["rewards"])
        if c.myopic:  # A.4: paid for its own subgoal only; nothing after it
            rewards = myopic_reward(beta, c.reward_final, c.step_cost)
            at_subgoal = torch.zeros_like(rewards)
        elif not c.has_value:  # No-value ablation: the next option's own estimate
            at_subgoal = self._next_option_estimate(batch, future, beta)
        else:  # FDO: V^-(s'; xi[1:])
            at_subgoal = v_next
        q_next = self._next_option_value(batch, goal, future)
        target = q_target(rewards, beta, at_subgoal, q_next, c.gamma)  # eq. 4
        if c.dqn.q_return_bound:
            reached = self.tensor(batch["has_boot"])
            if not c.myopic:  # only the last subgoal's return is exact
                reached = reached & (future[:, 0] == self.space.pad)
            bound = return_bound(
                reached,
                self.tensor(batch["boot_offset"]),
                self.tensor(batch["mc_sub"]),
                c.myopic,
                c.gamma,
                c.reward_final,
                c.step_cost,
            )
            target = torch.maximum(target, bound)
        return self._clip(target)

    def _v_target(self, batch, obs, seq, v_at_subgoal, v_unreached) -> torch.Tensor:
        """The target of eq. 3 for the first ``len(obs)`` rows of the batch: eq. 2, with the V
        floor if ``v_q_floor``, clipped."""
        m = len(obs)
        target = v_target(
            self.tensor(batch["mc_sub"][:m]),
            self.tensor(batch["boot_offset"][:m]),
            v_at_subgoal,
            self.tensor(batch["has_boot"][:m]),
            v_unreached,
            self.tensor(batch["mc_end"][:m]),
            self.config.gamma,
        )  # eq. 2
        if self.config.dqn.v_q_floor:
            target = v_floor(target, self.agent.q_target(obs, seq[:, 0], seq[:, 1:]).max(1).values)
        return self._clip(target)

    def _clip(self, target: torch.Tensor) -> torch.Tensor:
        c = self.config
        return (
            clip_target(target, c.gamma, c.reward_final, c.step_cost) if c.clip_targets else target
        )

    def _next_option_value(self, batch, goal, future) -> torch.Tensor:
        """max_a' Q_g^-(s', a'; xi), double-DQN style if configured, on the rows whose subgoal
        is not reached at s' (eq. 4 weighs it by 1 - beta; the other rows need none)."""
        out = torch.zeros(len(goal), device=self.device)
        going_on = batch["beta"] == 0
        if "dead" in batch:  # where the world failed there is no s' to go on from
            going_on &= ~batch["dead"]
        rows = self.tensor(np.flatnonzero(going_on))
        if len(rows) == 0:
            return out
        next_obs = self.tensor(batch["next_obs"])[rows]
        goal, future = goal[rows], future[rows]
        q_next = self.agent.q_target(next_obs, goal, future)
        if self.config.dqn.double_q:
            best = self.agent.q(next_obs, goal, future).argmax(1, keepdim=True)
            out[rows] = q_next.gather(1, best).squeeze(1)
        else:
            out[rows] = q_next.max(1).values
        return out

    def _lagged_values(self, batch, obs, seq, future, beta, for_q: bool, for_v: bool):
        """Every V^- an update needs, in one forward pass of the lagged value net:
        ``v_at_subgoal`` V^-(s_t'; xi[1:]) and ``v_unreached`` V^-(s_t; xi) for eq. 2 (on the V
        rows whose subgoal is / is not reached within the episode), and ``v_next``
        V^-(s'; xi[1:]) for eq. 4 (on the Q rows whose subgoal is reached at s'). Rows that need
        no value stay out of the pass (they get 0)."""
        m, pad = self.config.v_batch_size, self.space.pad
        dev = self.device
        v_at_subgoal, v_unreached = torch.zeros(m, device=dev), torch.zeros(m, device=dev)
        v_next = torch.zeros(len(beta), device=dev)
        none = torch.zeros(0, dtype=torch.long, device=dev)
        has_boot = self.tensor(batch["has_boot"][:m])
        reached, unreached = none, none
        if for_v:
            reached, unreached = has_boot.nonzero().squeeze(1), (~has_boot).nonzero().squeeze(1)
        at_subgoal = none
        if for_q:
            at_subgoal = ((beta > 0) & (future[:, 0] != pad)).nonzero().squeeze(1)
        # the remaining sequence xi[1:], padded back to the stored width
        rest = torch.cat([future, torch.full((len(future), 1), pad, device=dev)], dim=1)
        parts = [
            (self.tensor(batch["boot_obs"][:m])[reached], rest[:m][reached]),
            (obs[:m][unreached], seq[:m][unreached]),
            (self.tensor(batch["next_obs"])[at_subgoal], rest[at_subgoal]),
        ]
        sizes = [len(o) for o, _ in parts]
        if sum(sizes) == 0:
            return v_at_subgoal, v_unreached, v_next
        values = self.agent.v_target(
            torch.cat([o for o, _ in parts]), torch.cat([s for _, s in parts])
        )
        first, second, third = torch.split(values, sizes)
        v_at_subgoal[reached], v_unreached[unreached], v_next[at_subgoal] = first, second, third
        return v_at_subgoal, v_unreached, v_next

    def _next_option_estimate(self, batch, future, beta) -> torch.Tensor:
        """The No-value ablation's continuation: the next option's greedy lagged estimate."""
        rows = ((beta > 0) & (future[:, 0] != self.space.pad)).nonzero().squeeze(1)
        next_obs = self.tensor(batch["next_obs"])[rows]
        estimate = torch.zeros(0, device=self.device)
        if len(rows):
            estimate = self.agent.sequence_value(next_obs, future[rows], target=True)
        return no_value_continuation(len(beta), rows, estimate)
