"""The GCN-LTL and GRU-LTL baselines (A.4) in a continuous world (Navigation): a Gaussian actor
pi(a | s; phi) and a critic V(s; phi) conditioned on the task formula, and the policy that
executes a task with them.

The nets are those of the option learner (``fdo.nets.continuous``): perception MLP on the
normalised observation, ++ the task's embedding, -> head MLP (Tanh and a Gaussian for the actor,
ReLU and one value for the critic). The task's embedding is the formula encoder of the grid
baselines (``fdo.nets.formula``: the R-GCN for GCN-LTL, the GRU for GRU-LTL), one per net, and
what it reads is `FormulaAgent.condition`'s: the progressed task (GCN-LTL) or the task as given
(GRU-LTL). ``fdo.agents.formula.ppo`` trains it with PPO; ``agent.pt`` holds it weights-only
(tag ``fdo-formula-ppo-agent-v1``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from fdo.agents.formula.agent import TaskConditioned, TaskExecution
from fdo.agents.on_policy.gaussian import GaussianAgent
from fdo.logic import FALSE, Formula
from fdo.nets.continuous import (
    GaussianActor,
    OptionValue,
    RunningNorm,
    gaussian_log_prob,
)
from fdo.nets.formula import make_formula_encoder

FORMAT = "fdo-formula-ppo-agent-v1"

TASK_DIM = 32
"""Width of the task's embedding (A.9: 32-d, as the grid baselines' encoders)."""


class _OnTask:
    """A net of ``fdo.nets.continuous`` conditioned on a task formula: it is built with a
    subgoal slot ``TASK_DIM`` wide and no future, and that slot holds enc(phi) instead of a
    one-hot, so the trunk is perception(s) ++ enc(phi) -> head MLP."""

    def trunk(self, obs: torch.Tensor, embedding: torch.Tensor, future=None) -> torch.Tensor:
        return self.head(torch.cat([self.perception(obs), embedding], dim=1))

    def forward(self, obs: torch.Tensor, formulas: Sequence[Formula]):
        return super().forward(obs, self.formula_encoder(list(formulas)), None)


class FormulaActor(_OnTask, GaussianActor):
    """pi(a | s; phi): mean and std of a Gaussian over the action vector (A.9's actor)."""

    def __init__(
        self,
        obs_dim,
        action_dim,
        propositions,
        encoder,
        perception,
        hidden,
        gcn_steps,
        max_std,
        mean="linear",
    ):
        super().__init__(
            obs_dim,
            TASK_DIM,
            action_dim,
            use_future=False,
            perception=perception,
            hidden=hidden,
            max_std=max_std,
            mean=mean,
        )
        self.formula_encoder = make_formula_encoder(encoder, propositions, TASK_DIM, gcn_steps)


class FormulaValue(_OnTask, OptionValue):
    """V(s; phi): the critic of the task MDP, one value per row."""

    def __init__(self, obs_dim, propositions, encoder, perception, hidden, gcn_steps):
        super().__init__(obs_dim, TASK_DIM, use_future=False, perception=perception, hidden=hidden)
        self.formula_encoder = make_formula_encoder(encoder, propositions, TASK_DIM, gcn_steps)


class FormulaPPOAgent(TaskConditioned, GaussianAgent):
    OPTIONS = False  # it reads formulas, not subgoals
    """pi(a | s; phi) and V(s; phi) over one observation normaliser (GCN-LTL, GRU-LTL)."""

    FORMAT = FORMAT
    EXECUTOR = "formula-gaussian"
    """Tasks are executed by pi(a | s; task) (`fdo.evaluate.zero_shot.make_policy`)."""

    def build(self) -> None:
        c, n_actions = self.config, self.n_actions
        dim = self.obs_shape[0]
        nets = dict(
            propositions=self.propositions,
            encoder=c.encoder,
            perception=c.ppo.perception_hidden,
            hidden=c.hidden,
            gcn_steps=c.gcn_steps,
        )
        self.norm = RunningNorm(dim)
        self.actor = FormulaActor(
            dim, n_actions, **nets, max_std=c.ppo.max_std, mean=c.ppo.actor_mean
        )
        self.critic = FormulaValue(dim, **nets)
        self.v = None  # no multi-step value (A.4)

    def distribution(self, x: torch.Tensor, formulas) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and std of pi(. | s; phi) for normalised observations ``x``."""
        return self.actor(x, formulas)

    def evaluate(self, x: torch.Tensor, formulas, actions: torch.Tensor):
        """log pi(u | s; phi) of the Gaussian samples ``actions`` and V(s; phi) (as
        `fdo.agents.PPOAgent.evaluate`)."""
        mean, std = self.actor(x, formulas)
        return gaussian_log_prob(mean, std, actions), self.critic(x, formulas)

    @torch.no_grad()
    def act(self, obs, formulas, noise: np.ndarray | None = None):
        """Actions, their log-probabilities and V(s; phi) for every row. ``noise`` (standard
        normal, the caller's generator) samples the Gaussian; None acts with its mean."""
        x = self.features(obs)
        mean, std = self.actor(x, formulas)
        if noise is not None:  # drawn on the CPU (the caller's generator), whatever the device
            actions = mean + std * torch.from_numpy(noise).to(mean.device, torch.float32)
        else:
            actions = mean
        logp = gaussian_log_prob(mean, std, actions)
        value = self.critic(x, formulas)
        return actions.cpu().numpy(), logp.cpu().numpy(), value.cpu().numpy()

    @torch.no_grad()
    def value(self, obs, formulas) -> torch.Tensor:
        """V(s; phi)."""
        return self.critic(self.features(obs), formulas)


class FormulaGaussianPolicy(TaskExecution):
    """Task execution with pi(a | s; phi) for a batch of episodes of a continuous world (and
    ``fail``, for a robot that leaves a bounded world). Actions are samples of the Gaussian
    from a generator of each episode's own seed (``stochastic``, as in training) or its mean,
    clipped to the action box."""

    def __init__(self, agent: FormulaPPOAgent, stochastic: bool = True, seed: int = 0):
        self.agent, self.stochastic, self.seed = agent, stochastic, seed

    def reset(self, formulas: list[Formula], seeds: list[int] | None = None) -> None:
        super().reset(formulas, seeds)
        seeds = range(len(formulas)) if seeds is None else seeds
        self.rngs = [np.random.default_rng([self.seed, int(s)]) for s in seeds]

    def fail(self, mask: np.ndarray) -> None:
        """End the episodes of ``mask`` as failures (the robot left a bounded world)."""
        for b in np.flatnonzero(mask):
            self.formulas[b] = FALSE

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        actions = np.zeros((len(obs), self.agent.n_actions), dtype=np.float64)
        live, phi = self.live_conditions()
        if len(live) == 0:
            return actions
        mean, std = self.agent.distribution(self.agent.features(obs[live]), phi)
        mean, std = mean.cpu().numpy().astype(np.float64), std.cpu().numpy().astype(np.float64)
        if self.stochastic:  # a ~ pi(. | s; phi), as in training
            noise = np.stack([self.rngs[b].standard_normal(mean.shape[1]) for b in live])
            mean = mean + std * noise
        actions[live] = self.agent.to_world(mean)
        return actions
