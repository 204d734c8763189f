"""Option training in continuous worlds (Navigation): Algorithm 1 with PPO as the learner of
the options (A.10: "in the navigation domain, we use PPO"), batched over many worlds.

Reads top-down like the listing; each env of the batch runs its own episode:
  line 9-10   reset, draw N_S sequences of the current level, keep the lowest-valued (A.10)
  line 14-19  act with the Gaussian option pi_{xi[0]}(. | s; xi[1:]); switch when xi[0] holds
  line 26-28  a failed episode is relabelled with a sequence it did satisfy (HER, ratio 1.0)
  line 21     every ppo_steps env steps: PPO epochs over the rollout and the relabelled rows;
              the option critic V_g learns GAE returns that bootstrap from V(s'; xi[1:]) at a
              reached subgoal (eq. 4, on-policy form)
  line 22     the multi-step V learns eq. 2 from the episodes finished since the last update
              (or, ``v_target = lambda``, the sequence's TD(lambda) return on the rollout)
  line 5-7    the curriculum advances a level when the recent success rate reaches zeta
The loop (stepping, bookkeeping, the optimiser step, health checks) is `fdo.agents.base`, the
PPO loss and what both PPO learners share `fdo.agents.on_policy.layer`; the
arithmetic is `fdo.agents.on_policy.gae`; how the relabelled rows enter the update is in
docs/methods/options-ppo.md, "HER in an on-policy update".
"""

from __future__ import annotations

import numpy as np
import torch

from fdo.agents.base import to_tensor
from fdo.agents.on_policy.gae import (
    bootstrap_values,
    columns,
    hindsight_weight,
    option_gae,
)
from fdo.agents.on_policy.layer import OnPolicyTrainer
from fdo.agents.on_policy.ppo import ppo_update
from fdo.agents.on_policy.rollout import EPISODE_FIELDS, Rollout, as_tensor, stack_episodes
from fdo.agents.options.episodes import OptionEpisodes
from fdo.agents.options.ppo.agent import PPOAgent
from fdo.agents.options.rows import episode_rows
from fdo.agents.options.subgoals import remaining
from fdo.agents.options.targets import clip_target, myopic_reward, v_target


class PPOTrainer(OptionEpisodes, OnPolicyTrainer):
    """Algorithm 1 with PPO options: future-dependent Gaussian options, their critics, the
    multi-step value, curriculum, the adversarial scheme and HER."""

    def make_agent(self) -> PPOAgent:
        rings = self.world.subgoal_channels() if self.config.goal_planes else None
        return self.build_agent(PPOAgent, rings=rings)

    def make_buffer(self) -> Rollout:
        c = self.config
        self.horizon = c.ppo.ppo_steps // c.num_envs  # steps of every world per rollout
        dim = self.world.observation_shape[0]
        return Rollout(self.horizon, c.num_envs, dim, self.n_actions, self.width)

    def make_episode_arrays(self) -> None:
        super().make_episode_arrays()  # xi, what remains of it, the labels (`OptionEpisodes`)
        self.ep_logp = np.zeros((self.config.num_envs, self.limit), dtype=np.float32)
        self.last_update: dict = {}

    # ------------------------------------------------------------------ lines 9-19
    # the episode's sequence, the adversarial choice and the option switch: `OptionEpisodes`
    def act(self, obs: np.ndarray, conditions) -> np.ndarray:
        noise = self.rng.standard_normal((len(obs), self.n_actions))
        actions, logp, value = self.agent.act(obs, conditions, noise)  # a ~ pi_g(. | s; xi)
        r, t = self.buffer, self.buffer.t
        r.obs[t], r.seq[t], r.actions[t], r.logp[t], r.value[t] = (
            obs,
            conditions,
            actions,
            logp,
            value,
        )
        self.ep_logp[np.arange(len(obs)), self.ep_len] = logp
        return actions  # Gaussian samples u; the world gets world_action(u)

    def record_step(self, labels: np.ndarray, t: np.ndarray):
        c, r, rows = self.config, self.buffer, np.arange(len(t))
        reached, success = self.advance(labels, t)  # lines 17-18
        if c.myopic:  # A.4: each option is paid R_F for its own subgoal
            reward = myopic_reward(reached.astype(np.float32), c.reward_final, c.step_cost)
        else:
            reward = np.where(success, c.reward_final, 0.0) - c.step_cost
        k = r.t
        r.next_obs[k] = self.ep_obs[rows, t + 1]  # s_{t+1}, before any reset
        r.reward[k], r.beta[k], r.last[k] = reward, reached, success
        r.truncated[k] = ~success & (self.ep_len >= self.limit)
        r.t += 1
        return success, success  # an episode ends when its last subgoal is reached

    # ------------------------------------------------------------------ lines 26-31
    def store_episode(self, b: int, n: int, success: bool, terminal: bool) -> None:
        c = self.config
        labels = self.ep_labels[b, :n]
        seq, her = self.relabel(b, n, success)  # lines 26-28: xi' the episode did satisfy
        if not (her or c.has_value):
            return  # its steps were in a rollout already; nothing else learns from it
        rows = episode_rows(
            self.space, labels, np.zeros(n), seq, c.gamma, c.step_cost, c.reward_final
        )
        m = len(rows.rewards)  # a relabelled episode ends where xi'[-1] is reached
        self.buffer.episodes.append(
            {
                "obs": self.ep_obs[b, : m + 1].copy(),
                "actions": self.ep_actions[b, :m].copy(),
                "logp": self.ep_logp[b, :m].copy(),
                **{k: getattr(rows, k) for k in EPISODE_FIELDS[3:]},
                "her": her,
            }
        )

    # ------------------------------------------------------------------ lines 21-22
    def run_updates(self, before: int) -> None:
        c = self.config
        on_policy = self._rollout_rows()  # GAE of the rollout, cut at option boundaries
        hindsight = self._hindsight_rows()  # the relabelled episodes, under xi'
        data = _concat(on_policy, hindsight, self.device)
        data["x"] = self.agent.features(data.pop("obs"))  # normalised once for all epochs
        values = None
        if c.has_value:  # eq. 2's targets, or the sequence's TD(lambda) returns
            values = self._value_rows() if c.ppo.v_target == "eq2" else self._value_lambda_rows()
        agent = self.agent

        def evaluate(idx):  # pi_g and V_g of the minibatch (V_g -> GAE)
            goal, future = agent.split(data["seq"][idx])
            x = data["x"][idx]
            return (*agent.actor(x, goal, future), agent.critic(x, goal, future))

        ppo_update(self, data, evaluate, _ValueRegression(self, values))  # fdo.agents.on_policy.ppo
        self.last_update["hindsight_rows"] = len(hindsight["adv"]) if hindsight else 0
        # the normaliser moves only now, so the next rollout acts under one fixed map
        self.agent.norm.update(torch.from_numpy(self.buffer.obs.reshape(len(self.buffer), -1)))
        self.buffer.clear()

    # ------------------------------------------------------------------ the update's rows
    @torch.no_grad()
    def _continuation(self, x_next: torch.Tensor, rest: np.ndarray) -> torch.Tensor:
        """What an option that reaches its subgoal at s' is paid after it (eq. 4): V(s';
        xi[1:]) for FDO, the next option's own V_{xi[1]}(s'; xi[2:]) in the No-value ablation,
        nothing for the myopic Option baseline (and nothing after the last subgoal)."""
        c = self.config
        if c.myopic or len(rest) == 0:
            return torch.zeros(len(rest), device=self.device)
        rest_t = self.tensor(rest)
        if c.has_value:
            return self.agent.v(x_next, rest_t)
        empty = rest_t[:, 0] == self.space.pad
        goal = rest_t[:, 0].clamp(max=self.space.n - 1)
        value = self.agent.critic(x_next, goal, rest_t[:, 1:])
        return torch.where(empty, torch.zeros_like(value), value)

    @torch.no_grad()
    def _boot(self, next_obs, seq, beta, last, own) -> np.ndarray:
        """The bootstrap of every row that does not go on with the same option: at a reached
        subgoal the continuation (0 after the last one), else (``own``: the rollout or the
        episode is cut there) V_g(s_{t+1}; xi_t) of the same option."""
        boot = np.zeros(len(seq), dtype=np.float32)
        switch = np.flatnonzero(beta & ~last)
        own = np.flatnonzero(own)
        x = self.agent.features(next_obs[switch])
        boot[switch] = self._continuation(x, remaining(seq[switch], self.space.pad)).cpu().numpy()
        if len(own):
            boot[own] = self.agent.option_value(next_obs[own], seq[own]).cpu().numpy()
        return boot

    def _rollout_rows(self) -> dict:
        c, r = self.config, self.buffer
        T, B = r.steps, r.num_envs
        cont = ~r.beta & ~r.truncated
        cont[-1] = False  # the rollout ends: bootstrap from V_g of the state it stopped in
        boot = self._boot(
            _flat(r.next_obs), _flat(r.seq), _flat(r.beta), _flat(r.last), _flat(~r.beta & ~cont)
        ).reshape(T, B)
        next_values = bootstrap_values(r.value, cont, boot)
        adv, ret = option_gae(r.reward, r.value, next_values, cont, c.gamma, c.ppo.gae_lambda)
        ret = self._clip_returns(ret)
        return dict(
            obs=_flat(r.obs),
            seq=_flat(r.seq),
            actions=_flat(r.actions),
            logp=_flat(r.logp),
            adv=_flat(adv),
            ret=_flat(ret),
            weight=np.ones(T * B, dtype=np.float32),
        )

    @torch.no_grad()
    def _hindsight_rows(self) -> dict | None:
        """The relabelled episodes as PPO rows: advantages and returns recomputed under xi'
        with the current critics, the 'old' log-probabilities recomputed under xi' (so PPO's
        ratio starts at 1), each row weighted by the truncated importance weight against the
        behaviour that took the action; at most one rollout's worth (ppo_steps) of rows."""
        c = self.config
        episodes = [e for e in self.buffer.episodes if e["her"]]
        if not episodes:
            return None
        ep = stack_episodes(episodes)
        seq, beta = ep["sequences"], ep["beta"].astype(bool)
        last = beta & (remaining(seq, self.space.pad)[:, 0] == self.space.pad)
        x = self.agent.features(ep["obs"])
        logp_old, value = self.agent.evaluate(x, seq, self.tensor(ep["actions"]))
        reward = ep["rewards"]
        if c.myopic:
            reward = myopic_reward(ep["beta"], c.reward_final, c.step_cost)
        boot = self._boot(ep["next_obs"], seq, beta, last, np.zeros(len(seq), bool))
        t, col = columns(ep["lengths"])
        grid = lambda a, fill=0: _grid(a, t, col, len(ep["lengths"]), fill)  # noqa: E731
        value = value.cpu().numpy()
        cont = grid(~beta, False)  # a relabelled episode ends at its last subgoal (beta)
        next_values = bootstrap_values(grid(value), cont, grid(boot))
        adv, ret = option_gae(
            grid(reward), grid(value), next_values, cont, c.gamma, c.ppo.gae_lambda
        )
        ret = self._clip_returns(ret)
        logp_old = logp_old.cpu().numpy()
        rows = dict(
            obs=ep["obs"],
            seq=seq,
            actions=ep["actions"],
            logp=logp_old,
            adv=adv[t, col],
            ret=ret[t, col],
            weight=hindsight_weight(logp_old, ep["logp"], c.ppo.her_is_clip),
        )
        return self._subsample(rows, c.ppo.ppo_steps)

    @torch.no_grad()
    def _value_rows(self) -> dict | None:
        """Eq. 2's targets for V on (at most ppo_steps) rows of the episodes finished since the
        last update, with the V of the last update standing in for the lagged V^-."""
        c = self.config
        if not self.buffer.episodes:
            return None
        ep = self._subsample(stack_episodes(self.buffer.episodes), c.ppo.ppo_steps, skip="lengths")
        seq, has_boot = ep["sequences"], ep["has_boot"].astype(bool)
        # one pass of V: V(s_t'; xi[1:]) where xi[0] is reached, V(s_t; xi) where it is not
        x = np.where(has_boot[:, None], ep["boot_obs"], ep["obs"])
        s = np.where(has_boot[:, None], remaining(seq, self.space.pad), seq)
        lagged = self.agent.v(self.agent.features(x), self.tensor(s))
        dev = self.device
        target = v_target(
            as_tensor(ep["mc_sub"], dev),
            as_tensor(ep["boot_offset"], dev),
            lagged,
            as_tensor(has_boot, dev),
            lagged,
            as_tensor(ep["mc_end"], dev),
            c.gamma,
        )  # eq. 2
        if c.clip_targets:
            target = clip_target(target, c.gamma, c.reward_final, c.step_cost)
        return dict(x=self.agent.features(ep["obs"]), seq=self.tensor(seq), target=target)

    @torch.no_grad()
    def _value_lambda_rows(self) -> dict:
        """``v_target = lambda`` (not in the paper): V(s_t; xi_t) regresses to the TD(lambda)
        return of the rest of the sequence on every row of the rollout. Its TD error bootstraps
        from V(s_{t+1}; xi_{t+1}), the sequence that remains after the step (xi_t[1:] where
        xi_t[0] is reached, 0 after the last subgoal), so the trace runs across option
        boundaries; it is cut where an episode ends or hits its step limit, and at the
        rollout's end (bootstrapped there from V of the state it stopped in)."""
        c, r, agent = self.config, self.buffer, self.agent
        T, B = r.steps, r.num_envs
        seq, beta, last = _flat(r.seq), _flat(r.beta), _flat(r.last)
        x = agent.features(_flat(r.obs))
        values = agent.v(x, self.tensor(seq)).cpu().numpy().reshape(T, B)
        after = np.where(beta[:, None], remaining(seq, self.space.pad), seq)  # xi_{t+1}
        boot = agent.v(agent.features(_flat(r.next_obs)), self.tensor(after)).cpu().numpy()
        boot = np.where(last, 0.0, boot).astype(np.float32).reshape(T, B)
        cont = ~r.last & ~r.truncated
        cont[-1] = False
        next_values = bootstrap_values(values, cont, boot)
        _, ret = option_gae(r.reward, values, next_values, cont, c.gamma, c.ppo.gae_lambda)
        target = self.tensor(self._clip_returns(ret).reshape(T * B))
        return dict(x=x, seq=self.tensor(seq), target=target)

    def _clip_returns(self, ret: np.ndarray) -> np.ndarray:
        """``clip_targets``: the option critic's GAE returns within the returns an option can
        have (`clip_target`, as V's eq. 2 targets)."""
        c = self.config
        if not c.clip_targets:
            return ret
        return clip_target(torch.from_numpy(ret), c.gamma, c.reward_final, c.step_cost).numpy()

    def _subsample(self, rows: dict, limit: int, skip: str | None = None) -> dict:
        n = len(rows["obs"])
        if n <= limit:
            return rows
        keep = np.sort(self.rng.choice(n, limit, replace=False))
        return {k: (v if k == skip else v[keep]) for k, v in rows.items()}

    # ------------------------------------------------------------------ logs and checkpoints
    def episode_state(self) -> dict:
        return {
            **super().episode_state(),
            "logp": to_tensor(self.ep_logp),
            "last_update": dict(self.last_update),
        }

    def load_episode_state(self, state: dict) -> None:
        super().load_episode_state(state)
        self.ep_logp[:] = state["logp"].numpy()
        self.last_update = dict(state["last_update"])


def _flat(a: np.ndarray) -> np.ndarray:
    """A time-major (T, N, ...) rollout array as T * N rows."""
    return a.reshape(a.shape[0] * a.shape[1], *a.shape[2:])


def _grid(a: np.ndarray, t: np.ndarray, col: np.ndarray, n_cols: int, fill=0) -> np.ndarray:
    """Rows of episodes laid end to end, as a time-major (max length, episodes) array."""
    out = np.full((int(t.max()) + 1, n_cols), fill, dtype=a.dtype)
    out[t, col] = a
    return out


def _concat(a: dict, b: dict | None, device: torch.device | None = None) -> dict:
    """Rows of both parts, as tensors on ``device``."""
    rows = a if b is None else {k: np.concatenate([a[k], b[k]]) for k in a}
    return {k: as_tensor(v, device) for k, v in rows.items()}


class _ValueRegression:
    """Eq. 3 on eq. 2's targets (or the TD(lambda) returns) beside PPO's loss: ``v_batch_size``
    rows of ``values`` per minibatch, cycling through a fresh shuffle every epoch (drawn also
    without V, so that every method's run draws the same numbers)."""

    def __init__(self, trainer: PPOTrainer, values: dict | None):
        self.trainer, self.values = trainer, values  # None: no V (No-value, Option)
        self.n = 0 if values is None else len(values["target"])
        self.rows = min(trainer.config.v_batch_size, self.n)

    def epoch(self) -> None:
        self.order = self.trainer.rng.permutation(max(self.n, 1))

    def loss(self, i: int) -> torch.Tensor | None:
        if not self.rows:
            return None
        v = self.trainer.tensor(self.order[np.arange(i * self.rows, (i + 1) * self.rows) % self.n])
        values = self.values
        error = self.trainer.agent.v(values["x"][v], values["seq"][v]) - values["target"][v]
        v_loss = 0.5 * error.pow(2).mean()
        self.trainer.stats.v_loss = float(v_loss.detach())
        return v_loss
