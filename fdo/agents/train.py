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
from fdo.logic import sample_sequence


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
        self.optimizer = torch.optim.Adam(params, lr=c.lr, eps=c.adam_eps, betas=c.adam_betas)
        # Sequences are stored one column wider than the longest, so xi[1:] is never empty.
        width = c.max_level + 1
        self.buffer = EpisodeReplay(
            c.buffer_size, self.world.observation_shape, width, self.space.pad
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
        out = np.full((n, self.width), self.space.pad, dtype=np.int64)
        for i in range(n):
            seq = sample_sequence(
                self.rng, self.space.propositions, length, p_negated=self.config.p_negated
            )
            out[i, :length] = [self.space.index(lit) for lit in seq]
        return out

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
        loss = torch.zeros(())
        if with_q:
            next_obs = torch.from_numpy(batch["next_obs"])
            with torch.no_grad():
                next_q = self._next_option_value(next_obs, goal, future)
                if c.method == "option":
                    # Myopic options (A.4): each is paid R_F for its own subgoal and ends there.
                    rewards = beta * c.reward_final - c.step_cost
                    next_v = torch.zeros_like(rewards)
                else:
                    next_v = self._continuation_value(next_obs, future, beta)
                target = q_target(rewards, beta, next_v, next_q, c.gamma)  # eq. 4
            q = agent.q(obs, goal, future).gather(1, torch.from_numpy(batch["actions"])[:, None])
            q_loss = F.smooth_l1_loss(q.squeeze(1), target)  # eq. 5
            loss = loss + q_loss
            self.stats.q_loss = float(q_loss.detach())
        if with_v:
            m = c.v_batch_size
            boot_obs = torch.from_numpy(batch["boot_obs"][:m])
            has_boot = torch.from_numpy(batch["has_boot"][:m])
            with torch.no_grad():  # each row needs only one of the two bootstraps of eq. 2
                boot_v, own_v = torch.zeros(m), torch.zeros(m)
                hit, miss = torch.nonzero(has_boot).squeeze(1), torch.nonzero(~has_boot).squeeze(1)
                if len(hit):
                    boot_v[hit] = agent.v_target(boot_obs[hit], future[:m][hit])
                if len(miss):
                    own_v[miss] = agent.v_target(obs[:m][miss], seq[:m][miss])
                target_v = v_target(
                    torch.from_numpy(batch["mc_sub"][:m]),
                    torch.from_numpy(batch["boot_offset"][:m]),
                    boot_v,
                    has_boot,
                    own_v,
                    torch.from_numpy(batch["mc_end"][:m]),
                    c.gamma,
                )  # eq. 2
            v_loss = F.smooth_l1_loss(agent.v(obs[:m], seq[:m]), target_v)  # eq. 3
            loss = loss + v_loss
            self.stats.v_loss = float(v_loss.detach())
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(
            [p for g in self.optimizer.param_groups for p in g["params"]], c.grad_clip
        )
        self.optimizer.step()
        self.stats.updates += 1

    def _next_option_value(self, next_obs, goal, future) -> torch.Tensor:
        """max_a' Q_g^-(s', a'; xi), double-DQN style if configured."""
        q_next = self.agent.q_target(next_obs, goal, future)
        if self.config.double_q:
            best = self.agent.q(next_obs, goal, future).argmax(1, keepdim=True)
            return q_next.gather(1, best).squeeze(1)
        return q_next.max(1).values

    def _continuation_value(self, next_obs, future, beta) -> torch.Tensor:
        """The value of what follows a reached subgoal: V^-(s'; future) in eq. 4, or, in the
        No-value ablation, the next option's own estimate max_a Q^-_{future[0]}(s', a; future[1:]).
        Only rows whose subgoal was reached (beta = 1) need it."""
        out = torch.zeros(len(beta))
        rows = torch.nonzero((beta > 0) & (future[:, 0] != self.space.pad)).squeeze(1)
        if len(rows) == 0:
            return out
        if self.agent.v is not None:
            out[rows] = self.agent.v_target(next_obs[rows], future[rows])
        else:
            out[rows] = self.agent.sequence_value(next_obs[rows], future[rows], target=True)
        return out


# ---------------------------------------------------------------------- checkpoints
CHECKPOINT_FORMAT = "fdo-trainer-v1"


RUNTIME_FIELDS = {"threads"}  # how a run executes, not what it computes: may change on resume


def config_diff(a: TrainConfig, b: TrainConfig) -> list[str]:
    da, db = a.to_dict(), b.to_dict()
    return [
        f"{k}: {da[k]!r} != {db[k]!r}" for k in da if da[k] != db[k] and k not in RUNTIME_FIELDS
    ]


def save_trainer(trainer: Trainer, path) -> None:
    """Everything a resume needs (nets, optimiser, buffer, worlds, RNGs, episodes in flight),
    written to a temporary file and renamed, so an interrupted save never leaves half a file."""
    from pathlib import Path

    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(
        {"format": CHECKPOINT_FORMAT, "config": trainer.config.to_dict(), "trainer": trainer}, tmp
    )
    tmp.replace(path)


def load_trainer(path, config: TrainConfig | None = None) -> Trainer:
    """Load a resumable checkpoint; if ``config`` is given it must equal the saved one."""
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
        diff = config_diff(trainer.config, config)
        if diff:
            raise ValueError(f"{path} was written by another config: " + "; ".join(diff))
        for name in RUNTIME_FIELDS:
            setattr(trainer.config, name, getattr(config, name))
    return trainer
