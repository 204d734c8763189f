"""Training of the formula-conditioned baselines GCN-LTL and GRU-LTL (paper A.4, A.12).

A DQN ``Q(s, a; phi)`` on the task MDP of semantics.md, trained with the option agent's
perception, MLP, DQN hyperparameters, epsilon schedule and update intervals (A.12: "the same RL
algorithms ... and hyperparameters"), but without options, HER, V or a curriculum (A.4: they
take the task formula itself as input, so none of these applies). Each env of the batch:

  reset        a fresh layout and a task drawn from the evaluation samplers: one of
               ``eval_tasks`` chosen uniformly (DNF or Recursive with probability 1/2 each, A.3;
               fig9's long:4/6/8, A.6), from a seed stream of its own (below)
  act          epsilon-greedy on Q(s, .; phi), phi = the progressed task (GCN-LTL) or the task as
               given (GRU-LTL); see ``FormulaAgent.condition``
  step         progress the task on the step's label; reward -c, plus R_F when it becomes true
  episode end  true, false, or the world's step limit (a time-out bootstraps; true/false do not)
  update       every ``q_update_every`` env steps, one minibatch through the DQN target
               r + gamma * (1 - terminal) * max_a' Q^-(s', a'; phi'); lagged copy synced every
               ``target_update_every`` env steps

Training tasks come from ``SeedSequence(seed, spawn_key=(TASK_STREAM,))``; evaluation tasks from
``SeedSequence([eval_seed, episode])`` (``fdo.evaluate.zero_shot``). Spawned and root seed
sequences are independent streams, so the baselines never train on the evaluation draws by
construction (a short task may still recur by chance: the samplers' space is finite).
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from fdo.agents.buffer import FormulaReplay
from fdo.agents.config import FORMULA_METHODS, TrainConfig
from fdo.agents.curriculum import Curriculum
from fdo.agents.formula_agent import FormulaAgent
from fdo.agents.train import Stats, Trainer, make_world
from fdo.logic import FALSE, TRUE, Formula, progress
from fdo.logic.sampling import family_sampler

TASK_STREAM = 1
"""Spawn key of the training-task stream (disjoint from the evaluation seeds)."""


class FormulaTrainer:
    """All the state of one baseline run; ``fdo.agents.train.save_trainer`` / ``load_trainer``
    save and resume it whole, as for the option trainer."""

    def __init__(self, config: TrainConfig):
        if config.method not in FORMULA_METHODS:
            raise ValueError(f"FormulaTrainer trains {FORMULA_METHODS}, not {config.method!r}")
        self.config = c = config
        torch.manual_seed(c.seed)
        self.rng = np.random.default_rng(c.seed)
        self.task_rng = np.random.default_rng(
            np.random.SeedSequence(c.seed, spawn_key=(TASK_STREAM,))
        )
        self.world = make_world(c, c.num_envs)
        self.agent = FormulaAgent(
            c, self.world.observation_shape, self.world.n_actions, self.world.propositions
        )
        self.optimizer = torch.optim.Adam(
            self.agent.q.parameters(), lr=c.lr, eps=c.adam_eps, betas=c.adam_betas
        )
        self.buffer = FormulaReplay(
            c.buffer_size, self.world.observation_shape, packed=self.world.binary_observations
        )
        # One level that never advances: no curriculum (A.4); it keeps the success-rate log.
        self.curriculum = Curriculum(1, c.level_threshold, c.level_window)
        self.stats = Stats()
        self.limit = self.world.max_episode_steps
        B = c.num_envs
        self.ep_obs = np.zeros((B, self.limit + 1, *self.world.observation_shape), dtype=np.uint8)
        self.ep_actions = np.zeros((B, self.limit), dtype=np.int64)
        self.ep_rewards = np.zeros((B, self.limit), dtype=np.float32)
        self.ep_len = np.zeros(B, dtype=np.int64)
        self.tasks: list[Formula] = [TRUE] * B  # the task as drawn
        self.live: list[Formula] = [TRUE] * B  # the task progressed so far
        self.ep_phi: list[list[Formula]] = [[] for _ in range(B)]  # what Q saw at each frame
        self.obs = self.world.reset(seed=c.seed)
        self._start_episodes(np.ones(B, dtype=bool))

    # ------------------------------------------------------------------ episodes
    def draw_task(self) -> Formula:
        # A family of eval_tasks, uniformly: floor(u * n) with one uniform u in [0, 1), so that
        # ("dnf", "recursive") draws DNF when u < 0.5, as before eval_tasks was read here.
        tasks = self.config.eval_tasks
        spec = tasks[int(self.task_rng.random() * len(tasks))]
        return family_sampler(spec)(self.task_rng, self.world.propositions)

    def _start_episodes(self, mask: np.ndarray) -> None:
        for b in np.flatnonzero(mask):
            task = self.draw_task()
            self.tasks[b] = self.live[b] = task
            self.ep_phi[b] = [self.agent.condition(task, task)]
            self.ep_len[b] = 0
            self.ep_obs[b, 0] = self.obs[b]

    # The option trainer's epsilon schedule and epsilon-greedy choice, unchanged (A.12): both
    # only read config, stats, rng, world and agent.q_values, which mean the same here.
    epsilon = Trainer.epsilon
    act = Trainer.act

    # ------------------------------------------------------------------ one vector step
    def step(self) -> None:
        c, B = self.config, self.config.num_envs
        phi = [self.ep_phi[b][-1] for b in range(B)]
        actions = self.act(self.obs, phi, self.epsilon())
        obs, labels = self.world.step(actions)
        names = self.world.propositions
        self.live = [
            progress(f, frozenset() if label < 0 else frozenset((names[label],)))
            for f, label in zip(self.live, labels)
        ]
        success = np.array([f == TRUE for f in self.live])
        terminal = success | np.array([f == FALSE for f in self.live])
        rows, t = np.arange(B), self.ep_len
        self.ep_actions[rows, t] = actions
        self.ep_rewards[rows, t] = -c.step_cost + c.reward_final * success
        self.ep_obs[rows, t + 1] = obs
        for b in range(B):
            self.ep_phi[b].append(self.agent.condition(self.tasks[b], self.live[b]))
        self.ep_len += 1
        done = terminal | (self.ep_len >= self.limit)
        self.obs = obs
        for b in np.flatnonzero(done):
            self._finish_episode(int(b), bool(success[b]), bool(terminal[b]))
        if done.any():
            self.obs = self.world.reset_where(done)
            self._start_episodes(done)
        before = self.stats.env_steps
        self.stats.env_steps += B
        self._maybe_update(before)

    def _finish_episode(self, b: int, success: bool, terminal: bool) -> None:
        n = int(self.ep_len[b])
        ends = np.zeros(n, dtype=bool)
        ends[-1] = terminal
        self.curriculum.record(success)
        self.stats.episodes += 1
        self.stats.successes += success
        self.stats.recent = (self.stats.recent + [(success, n)])[-200:]
        self.buffer.add(
            self.ep_obs[b, : n + 1],
            self.ep_phi[b],
            self.ep_actions[b, :n],
            self.ep_rewards[b, :n],
            ends,
        )

    # ------------------------------------------------------------------ DQN updates
    def _maybe_update(self, before: int) -> None:
        c = self.config
        if self.stats.env_steps < c.learning_starts or len(self.buffer) < c.batch_size:
            return
        for _ in range(self.stats.env_steps // c.q_update_every - before // c.q_update_every):
            self.update()
        if self.stats.env_steps // c.target_update_every != before // c.target_update_every:
            self.agent.sync_targets()

    def update(self) -> None:
        c, agent = self.config, self.agent
        batch = self.buffer.sample(c.batch_size, self.rng)
        obs = torch.from_numpy(batch["obs"])
        next_obs = torch.from_numpy(batch["next_obs"])
        rewards = torch.from_numpy(batch["rewards"])
        live = 1.0 - torch.from_numpy(batch["terminal"]).float()
        with torch.no_grad():
            next_q = agent.q_target(next_obs, batch["next_formulas"])
            if c.double_q:
                best = agent.q(next_obs, batch["next_formulas"]).argmax(1, keepdim=True)
                next_v = next_q.gather(1, best).squeeze(1)
            else:
                next_v = next_q.max(1).values
            target = rewards + c.gamma * live * next_v
        actions = torch.from_numpy(batch["actions"])[:, None]
        q = agent.q(obs, batch["formulas"]).gather(1, actions).squeeze(1)
        loss = F.smooth_l1_loss(q, target)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.agent.q.parameters(), c.grad_clip)
        self.optimizer.step()
        self.stats.updates += 1
        self.stats.q_loss = float(loss.detach())
