"""The formula-conditioned agents of the GCN-LTL and GRU-LTL baselines (A.4): one Q(s, a; phi)
and its lagged copy, and the greedy policy that executes a task with it.

GCN-LTL (after LTL2Action) conditions on the task *progressed* through everything seen so far;
GRU-LTL (after Kuo et al. 2020) on the task *as given*, which never changes during an episode,
so it can only tell how far it got from the observation. `FormulaAgent.condition` is that one
difference; training (``fdo.agents.formula.dqn``) and execution (`FormulaPolicy`) both use it.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
import torch

from fdo.agents.config import TrainConfig
from fdo.agents.export import AgentBase
from fdo.envs.labels import symbols_of
from fdo.logic import FALSE, Formula, advance, is_open
from fdo.nets import FormulaCritic
from fdo.nets.device import as_device_tensor

FORMAT = "fdo-formula-agent-v1"


class TaskConditioned:
    """What a formula baseline's nets are conditioned on (both agents, both learners)."""

    config: TrainConfig

    def condition(self, task: Formula, progressed: Formula) -> Formula:
        """The progressed task (GCN-LTL) or the task as given (GRU-LTL)."""
        return progressed if self.config.progresses_task else task


class FormulaAgent(TaskConditioned, AgentBase):
    OPTIONS = False  # it reads formulas, not subgoals
    FORMAT = FORMAT
    EXECUTOR = "formula-q"
    """Tasks are executed greedily by Q(s, a; task) (`fdo.evaluate.zero_shot.make_policy`)."""

    def build(self) -> None:
        config = self.config
        self.q = FormulaCritic(
            self.obs_shape,
            self.n_actions,
            self.propositions,
            config.encoder,
            hidden=config.hidden,
            gcn_steps=config.gcn_steps,
            bf16=config.dqn.cnn_bf16,
        )
        self.q_target = copy.deepcopy(self.q).requires_grad_(False)
        self.v = None  # no multi-step value (A.4)

    def sync_targets(self) -> None:
        self.q_target.load_state_dict(self.q.state_dict())

    def q_values(self, obs, formulas: Sequence[Formula], target: bool = False) -> torch.Tensor:
        net = self.q_target if target else self.q
        return net(as_device_tensor(obs, self.device), list(formulas))


class TaskExecution:
    """A formula baseline's execution of a batch of tasks: the interface of the option
    planners (``reset``, ``act``, ``observe``, ``done``, ``formulas``, ``history``), so
    ``fdo.evaluate`` runs either. ``formulas`` holds each task progressed on every step's
    label, which decides success; ``act`` is the subclass's."""

    agent: TaskConditioned

    def reset(self, formulas: list[Formula], seeds: list[int] | None = None) -> None:
        self.tasks = list(formulas)
        self.formulas = list(formulas)
        self.history: list[list] = [[] for _ in formulas]  # no plans to show

    @property
    def done(self) -> np.ndarray:
        return np.array([not is_open(f) for f in self.formulas])

    def fail(self, mask: np.ndarray) -> None:
        """End the episodes of ``mask`` as failures (their world failed)."""
        for b in np.flatnonzero(mask):
            self.formulas[b] = FALSE

    def live_conditions(self) -> tuple[np.ndarray, list[Formula]]:
        """The episodes not yet over, and what the nets are conditioned on in each."""
        live = np.flatnonzero(~self.done)
        return live, [self.agent.condition(self.tasks[b], self.formulas[b]) for b in live]

    def observe(self, labels: np.ndarray) -> None:
        """Progress every live task on the step's label."""
        names = tuple(self.agent.propositions)
        for b, label in enumerate(labels):
            if is_open(self.formulas[b]):
                self.formulas[b], _ = advance(self.formulas[b], symbols_of(label, names))


class FormulaPolicy(TaskExecution):
    """Greedy task execution, argmax_a Q(s, a; phi) (a greedy policy draws nothing: the
    episodes' seeds are not needed)."""

    def __init__(self, agent: FormulaAgent):
        self.agent = agent

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        actions = np.zeros(len(obs), dtype=np.int64)
        live, phi = self.live_conditions()
        if len(live):
            actions[live] = self.agent.q_values(obs[live], phi).argmax(1).cpu().numpy()
        return actions
