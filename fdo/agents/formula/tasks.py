"""The task MDP of the formula-conditioned baselines GCN-LTL and GRU-LTL (paper A.4): what
their two learners share, the DQN of ``fdo.agents.formula.dqn`` (grids) and the PPO of
``fdo.agents.formula.ppo`` (continuous worlds).

  reset        a fresh layout and a task drawn from the evaluation samplers: one of
               ``eval_tasks`` chosen uniformly (DNF or Recursive with probability 1/2 each, A.3;
               fig9's long:4/6/8, A.6), from a seed stream of its own (below)
  condition    phi = the progressed task (GCN-LTL) or the task as given (GRU-LTL); see
               ``FormulaAgent.condition``
  step         progress the task on the step's label; reward -c, plus R_F when it becomes true
  episode end  true, false, or the world's step limit (a time-out bootstraps; true/false do not)

No options, HER, V or curriculum (A.4: the baselines take the task formula itself as input).
Training tasks come from ``SeedSequence(seed, spawn_key=(TASK_STREAM,))``; evaluation tasks from
``SeedSequence([eval_seed, episode])`` (``fdo.evaluate.zero_shot``). Spawned and root seed
sequences are independent streams, so the baselines never train on the evaluation draws by
construction (a short task may still recur by chance: the samplers' space is finite).
"""

from __future__ import annotations

import numpy as np

from fdo.agents.base import to_tensor
from fdo.agents.off_policy.replay import decode_formulas, encode_formulas
from fdo.agents.options.curriculum import Curriculum
from fdo.envs.labels import symbols_of
from fdo.logic import TRUE, Formula, advance, is_accepted, is_open
from fdo.logic.ttl.sampling import family_sampler

TASK_STREAM = 1
"""Spawn key of the training-task stream (disjoint from the evaluation seeds)."""


class FormulaTasks:
    """The episodes of a formula baseline's learner (a mixin before its learner layer:
    ``class X(FormulaTasks, OffPolicyTrainer)``): tasks drawn, progressed and rewarded."""

    def __init__(self, config, device=None):
        if not config.is_formula:
            raise ValueError(
                f"{type(self).__name__} trains gcn-ltl / gru-ltl, not {config.method!r}"
            )
        self.task_rng = np.random.default_rng(
            np.random.SeedSequence(config.seed, spawn_key=(TASK_STREAM,))
        )
        B = config.num_envs
        self.tasks: list[Formula] = [TRUE] * B  # the task as drawn
        self.live: list[Formula] = [TRUE] * B  # the task progressed so far
        self.ep_phi: list[list[Formula]] = [[] for _ in range(B)]  # what the nets saw per frame
        super().__init__(config, device)

    def make_episode_arrays(self) -> None:
        self.ep_rewards = np.zeros((self.config.num_envs, self.limit), dtype=np.float32)

    def make_curriculum(self) -> Curriculum:
        # One level that never advances: no curriculum (A.4); it keeps the success-rate log.
        c = self.config
        return Curriculum(1, c.level_threshold, c.level_window)

    # ------------------------------------------------------------------ episodes
    def draw_task(self) -> Formula:
        # A family of eval_tasks, uniformly: floor(u * n) with one uniform u in [0, 1), so that
        # ("dnf", "recursive") draws DNF when u < 0.5.
        tasks = self.config.eval_tasks
        spec = tasks[int(self.task_rng.random() * len(tasks))]
        return family_sampler(spec)(self.task_rng, self.world.propositions)

    def start_episodes(self, mask: np.ndarray) -> None:
        for b in np.flatnonzero(mask):
            task = self.draw_task()
            self.tasks[b] = self.live[b] = task
            self.ep_phi[b] = [self.agent.condition(task, task)]
            self.ep_len[b] = 0
            self.ep_obs[b, 0] = self.obs[b]

    def conditions(self) -> list[Formula]:
        return [phi[-1] for phi in self.ep_phi]

    def record_step(self, labels: np.ndarray, t: np.ndarray):
        """Progress every task on the step's label; reward -c, plus R_F when it becomes true."""
        c, names = self.config, self.world.propositions
        names = tuple(names)
        self.live = [advance(f, symbols_of(label, names))[0] for f, label in zip(self.live, labels)]
        success = np.array([is_accepted(f) for f in self.live])
        terminal = np.array([not is_open(f) for f in self.live])
        self.ep_rewards[np.arange(len(t)), t] = -c.step_cost + c.reward_final * success
        for b, phi in enumerate(self.ep_phi):
            phi.append(self.agent.condition(self.tasks[b], self.live[b]))
        return success, terminal

    # ------------------------------------------------------------------ checkpoint state
    def episode_state(self) -> dict:
        phis = [f for phi in self.ep_phi for f in phi]
        return {
            "rewards": to_tensor(self.ep_rewards),
            "task_rng": self.task_rng.bit_generator.state,
            "tasks": encode_formulas(self.tasks),
            "live": encode_formulas(self.live),
            "conditions": encode_formulas(phis),
            "condition_counts": [len(phi) for phi in self.ep_phi],
        }

    def load_episode_state(self, state: dict) -> None:
        self.ep_rewards[:] = state["rewards"].numpy()
        self.task_rng.bit_generator.state = state["task_rng"]
        self.tasks = decode_formulas(state["tasks"])
        self.live = decode_formulas(state["live"])
        phis = decode_formulas(state["conditions"])
        self.ep_phi, at = [], 0
        for n in state["condition_counts"]:
            self.ep_phi.append(phis[at : at + n])
            at += n
