"""Option training: Algorithm 1 of the paper (Appendix A.11), batched over many worlds.

Reads top-down like the listing. Each env of the batch runs its own episode:
  line 9-10   reset the world, draw N_S sequences of the current level, keep the lowest-valued
  line 14-19  act with the option of xi[0] conditioned on xi[1:]; switch when xi[0] is reached
  line 21-22  every few env steps: update Q by eq. 4-5 and V by eq. 2-3 from the replay buffer
  line 26-28  a failed episode is relabelled with a sequence it did satisfy (HER)
  line 30-31  the episode goes into the replay buffer
  line 5-7    the curriculum advances a level when the recent success rate reaches zeta
The listing in the paper is garbled; where we had to reconstruct, the comment says so.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import torch
import torch.nn.functional as F

from fdo.agents.agent import Agent
from fdo.agents.buffer import EpisodeReplay
from fdo.agents.config import TrainConfig
from fdo.agents.curriculum import Curriculum
from fdo.agents.episode import episode_rows, hindsight_sequence
from fdo.agents.targets import q_target, v_target
from fdo.envs import make_batch, resolve_env_id


@dataclass
class Stats:
    env_steps: int = 0
    updates: int = 0
    episodes: int = 0
    successes: int = 0
    relabelled: int = 0
    q_loss: float = float("nan")
    v_loss: float = float("nan")
    started: float = field(default_factory=time.time)
    recent: list = field(default_factory=list)  # (success, steps) of the last episodes


def make_world(config: TrainConfig, num_envs: int):
    return make_batch(resolve_env_id(config.env), num_envs)


class Trainer:
    """All the state of one training run; ``save``/``load`` capture it whole for exact resumes."""

    def __init__(self, config: TrainConfig):
        self.config = c = config
        torch.manual_seed(c.seed)
        self.rng = np.random.default_rng(c.seed)
        self.world = make_world(c, c.num_envs)
        self.agent = Agent(
            c, self.world.observation_shape, self.world.n_actions, self.world.propositions
        )
        self.space = self.agent.space
        params = list(self.agent.q.parameters())
        if self.agent.v is not None:
            params += list(self.agent.v.parameters())
        # One optimiser over both critics: their losses are summed and stepped together (same
        # learning rate and Adam settings in Table 2), which halves the per-update overhead.
        self.optimizer = torch.optim.Adam(
            params, lr=c.lr, eps=c.adam_eps, betas=c.adam_betas, fused=True
        )
        # Sequences are stored one column wider than the longest, so xi[1:] is never empty.
        width = c.max_level + 1
        self.buffer = EpisodeReplay(
            c.buffer_size,
            self.world.observation_shape,
            width,
            self.space.pad,
            packed=self.world.binary_observations,
        )
        self.curriculum = Curriculum(c.max_level, c.level_threshold, c.level_window)
        self.stats = Stats()
        self.limit = self.world.max_episode_steps
        B = c.num_envs
        self.ep_obs = np.zeros((B, self.limit + 1, *self.world.observation_shape), dtype=np.uint8)
        self.ep_actions = np.zeros((B, self.limit), dtype=np.int64)
        self.ep_labels = np.full((B, self.limit), -1, dtype=np.int64)
        self.ep_len = np.zeros(B, dtype=np.int64)
        self.ep_seq = np.full((B, width), self.space.pad, dtype=np.int64)  # xi of the episode
        self.seq = self.ep_seq.copy()  # what remains of it
        self.obs = self.world.reset(seed=c.seed)
        self._start_episodes(np.ones(B, dtype=bool))

    @property
    def width(self) -> int:
        """Columns of a stored subgoal sequence."""
        return self.ep_seq.shape[1]

    # ------------------------------------------------------------------ Algorithm 1, lines 9-10
    def _draw_sequences(self, n: int, length: int) -> np.ndarray:
        return self.space.sample(self.rng, n, length, self.width, self.config.p_negated)

    @torch.no_grad()
    def _start_episodes(self, mask: np.ndarray) -> None:
        envs = np.flatnonzero(mask)
        if len(envs) == 0:
            return
        n_s = self.config.n_candidates
        cands = self._draw_sequences(len(envs) * n_s, self.curriculum.level)
        if n_s > 1:  # adversarial scheme (A.10): train the candidate with the lowest value
            obs = np.repeat(self.obs[envs], n_s, axis=0)
            values = self.agent.sequence_value(obs, cands).numpy().reshape(len(envs), n_s)
            pick = values.argmin(1)
        else:
            pick = np.zeros(len(envs), dtype=np.int64)
        chosen = cands.reshape(len(envs), n_s, -1)[np.arange(len(envs)), pick]
        self.ep_seq[envs] = chosen
        self.seq[envs] = chosen
        self.ep_len[envs] = 0
        self.ep_obs[envs, 0] = self.obs[envs]

    # ------------------------------------------------------------------ Algorithm 1, line 14
    def epsilon(self) -> float:
        c = self.config
        frac = min(1.0, self.stats.env_steps / (c.eps_fraction * c.total_steps))
        return c.eps_init + frac * (c.eps_final - c.eps_init)

    @torch.no_grad()
    def act(self, obs: np.ndarray, seq: np.ndarray, eps: float) -> np.ndarray:
        greedy = self.agent.q_values(obs, seq).argmax(1).numpy()
        explore = self.rng.random(len(obs)) < eps
        random = self.rng.integers(0, self.world.n_actions, size=len(obs))
        return np.where(explore, random, greedy)

    # ------------------------------------------------------------------ one vector step
    def step(self) -> None:
        B = self.config.num_envs
        actions = self.act(self.obs, self.seq, self.epsilon())
        obs, labels = self.world.step(actions)
        rows = np.arange(B)
        t = self.ep_len
        self.ep_actions[rows, t] = actions
        self.ep_labels[rows, t] = labels
        self.ep_obs[rows, t + 1] = obs
        self.ep_len += 1
        # lines 17-18: the option's subgoal is reached -> the next option takes over
        reached = self.space.reached(self.seq[:, 0], labels)
        self.seq[reached] = np.concatenate(
            [self.seq[reached, 1:], np.full((int(reached.sum()), 1), self.space.pad)], axis=1
        )
        success = reached & (self.seq[:, 0] == self.space.pad)
        done = success | (self.ep_len >= self.limit)
        self.obs = obs
        for b in np.flatnonzero(done):
            self._finish_episode(int(b), bool(success[b]))
        if done.any():
            self.obs = self.world.reset_where(done)
            self._start_episodes(done)
        before = self.stats.env_steps
        self.stats.env_steps += B
        self._maybe_update(before)

    # ------------------------------------------------------------------ lines 26-31
    def _finish_episode(self, b: int, success: bool) -> None:
        c = self.config
        n = int(self.ep_len[b])
        labels, actions, seq = self.ep_labels[b, :n], self.ep_actions[b, :n], self.ep_seq[b]
        self.curriculum.record(success)
        self.stats.episodes += 1
        self.stats.successes += success
        self.stats.recent = (self.stats.recent + [(success, n)])[-200:]
        if not success and c.use_her and self.rng.random() < c.her_ratio:
            relabel = hindsight_sequence(
                self.space, labels, self.curriculum.level, self.width, c.p_negated, self.rng
            )
            if relabel is not None:
                seq = relabel
                self.stats.relabelled += 1
        rows = episode_rows(self.space, labels, actions, seq, c.gamma, c.step_cost, c.reward_final)
        self.buffer.add(self.ep_obs[b, : len(rows.actions) + 1], rows)

    # ------------------------------------------------------------------ lines 21-22
    def _maybe_update(self, before: int) -> None:
        c = self.config
        if self.stats.env_steps < c.learning_starts or len(self.buffer) < c.batch_size:
            return
        n_q = self.stats.env_steps // c.q_update_every - before // c.q_update_every
        n_v = self.stats.env_steps // c.v_update_every - before // c.v_update_every
        for i in range(max(n_q, n_v)):
            self.update(with_q=i < n_q, with_v=i < n_v and self.agent.v is not None)
        if self.stats.env_steps // c.target_update_every != before // c.target_update_every:
            self.agent.sync_targets()

    def update(self, with_q: bool = True, with_v: bool = True) -> None:
        c, agent = self.config, self.agent
        batch = self.buffer.sample(c.batch_size, self.rng)
        obs = torch.from_numpy(batch["obs"])
        seq = torch.from_numpy(batch["sequences"])
        goal, future = seq[:, 0], seq[:, 1:]
        rewards = torch.from_numpy(batch["rewards"])
        beta = torch.from_numpy(batch["beta"])
        with torch.no_grad():
            next_v = None
            if with_q and c.method == "option":
                # Myopic options (A.4): each is paid R_F for its own subgoal and ends there.
                rewards = beta * c.reward_final - c.step_cost
                next_v = torch.zeros_like(rewards)
            elif with_q and agent.v is None:  # No-value ablation: the next option's estimate
                next_v = self._continuation_value(batch, future, beta)
            if with_v or (with_q and next_v is None):  # every V^- of eq. 2 and eq. 4 at once
                boot_v, own_v, cont_v = self._value_targets(
                    batch, obs, seq, future, beta, with_q, with_v
                )
                next_v = cont_v if next_v is None else next_v
        loss = torch.zeros(())
        if with_q:
            with torch.no_grad():
                next_q = self._next_option_value(batch, goal, future)
                target = q_target(rewards, beta, next_v, next_q, c.gamma)  # eq. 4
                if c.q_return_bound:
                    bound = self._return_bound(batch, future)
                    target = torch.maximum(target, bound)
                target = self._clip(target)
            q = agent.q(obs, goal, future).gather(1, torch.from_numpy(batch["actions"])[:, None])
            q_loss = F.smooth_l1_loss(q.squeeze(1), target)  # eq. 5
            loss = loss + q_loss
            self.stats.q_loss = float(q_loss.detach())
        if with_v:
            m = c.v_batch_size
            with torch.no_grad():
                target_v = self._v_regression_target(batch, obs[:m], seq[:m], boot_v, own_v)
            v_loss = F.smooth_l1_loss(agent.v(obs[:m], seq[:m]), target_v)  # eq. 3
            loss = loss + v_loss
            self.stats.v_loss = float(v_loss.detach())
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(
            [p for g in self.optimizer.param_groups for p in g["params"]], c.grad_clip, foreach=True
        )
        self.optimizer.step()
        self.stats.updates += 1

    def _v_regression_target(self, batch, obs, seq, boot_v, own_v) -> torch.Tensor:
        """The target of eq. 3 for the first ``len(obs)`` rows of the batch: eq. 2, raised to
        the lagged critic's greedy value max_a Q^-_{xi[0]}(s, a; xi[1:]) with ``v_q_floor``
        (not in the paper), clipped."""
        m = len(obs)
        target = v_target(
            torch.from_numpy(batch["mc_sub"][:m]),
            torch.from_numpy(batch["boot_offset"][:m]),
            boot_v,
            torch.from_numpy(batch["has_boot"][:m]),
            own_v,
            torch.from_numpy(batch["mc_end"][:m]),
            self.config.gamma,
        )  # eq. 2
        if self.config.v_q_floor:
            greedy = self.agent.q_target(obs, seq[:, 0], seq[:, 1:]).max(1).values
            target = torch.maximum(target, greedy)
        return self._clip(target)

    def _return_bound(self, batch, future) -> torch.Tensor:
        """``q_return_bound``: the return the stored trajectory got from (s_t, a_t) until the
        option's subgoal was reached, on the rows where that return is exact (a lower bound of
        Q in a deterministic world); elsewhere the lowest return, i.e. no bound."""
        c = self.config
        floor = torch.tensor(-c.step_cost / (1 - c.gamma))
        reached = torch.from_numpy(batch["has_boot"])
        if c.method == "option":  # myopic options: -c per step and R_F at their own subgoal
            k = torch.from_numpy(batch["boot_offset"]).float()
            ret = (
                -c.step_cost * (1 - c.gamma**k) / (1 - c.gamma)
                + c.gamma ** (k - 1) * c.reward_final
            )
        else:  # only the last subgoal's return is exact (V^-(s_t'; empty) = 0); mc_sub holds it
            ret = torch.from_numpy(batch["mc_sub"])
            reached = reached & (future[:, 0] == self.space.pad)
        return torch.where(reached, ret, floor)

    def _clip(self, target: torch.Tensor) -> torch.Tensor:
        """Keep a target within the returns an option can have (``clip_targets``)."""
        c = self.config
        if not c.clip_targets:
            return target
        return target.clamp(-c.step_cost / (1 - c.gamma), c.reward_final - c.step_cost)

    def _next_option_value(self, batch, goal, future) -> torch.Tensor:
        """max_a' Q_g^-(s', a'; xi), double-DQN style if configured, on the rows whose subgoal
        is not reached at s' (eq. 4 weighs it by 1 - beta; about a third of a batch needs none)."""
        out = torch.zeros(len(goal))
        rows = torch.from_numpy(np.flatnonzero(batch["beta"] == 0))
        if len(rows) == 0:
            return out
        next_obs = torch.from_numpy(batch["next_obs"])[rows]
        goal, future = goal[rows], future[rows]
        q_next = self.agent.q_target(next_obs, goal, future)
        if self.config.double_q:
            best = self.agent.q(next_obs, goal, future).argmax(1, keepdim=True)
            out[rows] = q_next.gather(1, best).squeeze(1)
        else:
            out[rows] = q_next.max(1).values
        return out

    def _value_targets(self, batch, obs, seq, future, beta, with_q: bool, with_v: bool):
        """Every V^- an update needs, in one forward pass of the lagged value net: eq. 2's
        bootstrap for each V row (V^-(s_t'; xi[1:]) where the subgoal was reached within the
        episode, else V^-(s_t; xi)) and, for each Q row whose subgoal was reached, eq. 4's
        V^-(s'; future). Rows that need no value stay out of the pass (they get 0)."""
        m, pad = self.config.v_batch_size, self.space.pad
        wide = torch.cat([future, torch.full((len(future), 1), pad)], dim=1)  # seq's width
        has_boot = torch.from_numpy(batch["has_boot"][:m])
        hit, miss = torch.nonzero(has_boot).squeeze(1), torch.nonzero(~has_boot).squeeze(1)
        if not with_v:
            hit = miss = torch.zeros(0, dtype=torch.long)
        cont = torch.zeros(0, dtype=torch.long)
        if with_q:
            cont = torch.nonzero((beta > 0) & (future[:, 0] != pad)).squeeze(1)
        parts = [
            (torch.from_numpy(batch["boot_obs"][:m])[hit], wide[:m][hit]),
            (obs[:m][miss], seq[:m][miss]),
            (torch.from_numpy(batch["next_obs"])[cont], wide[cont]),
        ]
        sizes = [len(o) for o, _ in parts]
        values = torch.zeros(0)
        if sum(sizes):
            values = self.agent.v_target(
                torch.cat([o for o, _ in parts]), torch.cat([q for _, q in parts])
            )
        got_boot, got_own, got_cont = torch.split(values, sizes)
        boot_v, own_v, cont_v = torch.zeros(m), torch.zeros(m), torch.zeros(len(beta))
        boot_v[hit], own_v[miss], cont_v[cont] = got_boot, got_own, got_cont
        return boot_v, own_v, cont_v

    def _continuation_value(self, batch, future, beta) -> torch.Tensor:
        """The No-value ablation's stand-in for V^-(s'; future) in eq. 4: the next option's own
        estimate max_a Q^-_{future[0]}(s', a; future[1:]), on the rows whose subgoal was
        reached."""
        out = torch.zeros(len(beta))
        rows = torch.nonzero((beta > 0) & (future[:, 0] != self.space.pad)).squeeze(1)
        if len(rows):
            next_obs = torch.from_numpy(batch["next_obs"])[rows]
            out[rows] = self.agent.sequence_value(next_obs, future[rows], target=True)
        return out


# ---------------------------------------------------------------------- checkpoints
CHECKPOINT_FORMAT = "fdo-trainer-v1"


# how a run executes, not what it computes
RUNTIME_FIELDS = {"threads", "checkpoint_every", "snapshot_every"}
EXTENDABLE_FIELDS = {"total_steps"}  # a resume may move the budget (not below the steps taken)


def config_diff(a: TrainConfig, b: TrainConfig, ignore=frozenset()) -> list[str]:
    da, db = a.to_dict(), b.to_dict()
    skip = RUNTIME_FIELDS | set(ignore)
    return [f"{k}: {da[k]!r} != {db[k]!r}" for k in da if da[k] != db[k] and k not in skip]


def save_atomic(obj, path) -> None:
    """torch.save to a temporary file, then a rename: an interrupted save never leaves half a
    file, and a reader never sees one."""
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(obj, tmp)
    tmp.replace(path)


def save_trainer(trainer: Trainer, path) -> None:
    """Everything a resume needs (nets, optimiser, buffer, worlds, RNGs, episodes in flight)."""
    save_atomic(
        {"format": CHECKPOINT_FORMAT, "config": trainer.config.to_dict(), "trainer": trainer}, path
    )


def load_trainer(path, config: TrainConfig | None = None) -> Trainer:
    """Load a resumable checkpoint; if ``config`` is given it must equal the saved one, except
    for the fields that say how the run executes (``RUNTIME_FIELDS``) and its budget
    ``total_steps``, which may grow or shrink to no less than the steps already taken (extending
    a finished run). Epsilon's schedule is a fraction of ``total_steps``: a new budget re-times
    it from the resume on (no change once both schedules have reached ``eps_final``)."""
    try:
        data = torch.load(path, weights_only=False)
    except FileNotFoundError:
        raise
    except Exception as err:  # truncated or foreign file
        raise ValueError(
            f"{path}: not a readable fdo checkpoint ({type(err).__name__}: {err})"
        ) from None
    if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: not an fdo training checkpoint (format tag missing)")
    trainer = data["trainer"]
    if config is not None:
        diff = config_diff(trainer.config, config, ignore=EXTENDABLE_FIELDS)
        if diff:
            raise ValueError(f"{path} was written by another config: " + "; ".join(diff))
        if config.total_steps < trainer.stats.env_steps:
            raise ValueError(
                f"{path} has already taken {trainer.stats.env_steps:,} steps: "
                f"total_steps {config.total_steps:,} is less"
            )
        for name in RUNTIME_FIELDS | EXTENDABLE_FIELDS:
            setattr(trainer.config, name, getattr(config, name))
    return trainer
