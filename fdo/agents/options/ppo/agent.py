"""The agent of a continuous world (Navigation): Gaussian option actors pi_g(a | s; xi), option
critics V_g(s; xi) and the multi-step value V(s; xi), over one observation normaliser.

``fdo.agents.options.ppo.trainer`` trains it with PPO; ``agent.pt`` holds it in the weights-only
format of ``fdo.agents.export`` (tag ``fdo-ppo-agent-v1``).
"""

from __future__ import annotations

import numpy as np
import torch

from fdo.agents.on_policy.gaussian import GaussianAgent, as_tensor
from fdo.envs import make_batch, resolve_env_id
from fdo.nets.continuous import (
    GaussianActor,
    OptionValue,
    RunningNorm,
    VectorSequenceValue,
    gaussian_log_prob,
)

FORMAT = "fdo-ppo-agent-v1"


class PPOAgent(GaussianAgent):
    FORMAT = FORMAT
    EXECUTOR = "continuous-options"
    """Algorithm 2 with the shield (`fdo.planner.continuous`; `make_policy` picks it)."""
    EXTRA = ("planner",)
    planner: dict | None = None
    """The planner settings the agent ships with (as `fdo.agents.DQNAgent.planner`)."""

    def build(self, rings: tuple[int, int, int] | None = None) -> None:
        """``rings`` (with ``goal_planes``): where the observation keeps one block per
        proposition, ``(start, k, width)``, as the world's ``subgoal_channels()`` says; None
        asks the world of ``config.env``."""
        c, n_actions = self.config, self.n_actions
        dim, n = self.obs_shape[0], self.space.n
        nets = dict(perception=c.ppo.perception_hidden, hidden=c.hidden, gcn_steps=c.gcn_steps)
        self.rings = None
        if c.goal_planes:  # the subgoals' lidar rings as inputs (not in the paper)
            self.rings = check_rings(rings or ring_layout(c.env), dim, self.space.k, c.env)
            nets.update(rings=self.rings, n_rings=c.goal_planes)
        raw = None
        if self.rings is not None and c.ppo.rings_raw:
            start, k, width = self.rings
            raw = slice(start, start + k * width)
        self.norm = RunningNorm(dim, raw=raw)
        self.actor = GaussianActor(
            dim,
            n,
            n_actions,
            c.encoder,
            c.has_future,
            **nets,
            max_std=c.ppo.max_std,
            mean=c.ppo.actor_mean,
        )
        self.critic = OptionValue(dim, n, c.encoder, c.has_future, **nets)
        self.v = VectorSequenceValue(dim, n, c.encoder, **nets) if c.has_value else None

    def build_extras(self) -> dict:
        return {} if self.rings is None else {"rings": list(self.rings)}

    @classmethod
    def build_kwargs(cls, data: dict) -> dict:
        rings = data.get("rings")
        if rings is None:
            return {}
        if not isinstance(rings, (list, tuple)) or len(rings) != 3:
            raise ValueError(f"rings={rings!r} is not (start, k, width)")
        return {"rings": tuple(int(v) for v in rings)}

    # ------------------------------------------------------------------ the nets' inputs
    def split(self, sequences) -> tuple[torch.Tensor, torch.Tensor]:
        """(goal xi[0], future xi[1:]) of remaining sequences (padded; xi[0] must exist), on
        the agent's device."""
        seq = as_tensor(sequences, torch.long, self.device)
        return seq[:, 0], seq[:, 1:]

    # ------------------------------------------------------------------ the option's policy
    source: str | None = None
    """The file the agent was loaded from (`fdo.agents.load_agent`), for error messages."""

    def distribution(self, x: torch.Tensor, sequences) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and std of pi_{xi[0]}(. | s; xi[1:]) for normalised observations ``x``."""
        mean, std = self.actor(x, *self.split(sequences))
        if not torch.is_grad_enabled():  # acting, not a loss: say so if it is not finite
            self._check_finite(mean, std)
        return mean, std

    def _check_finite(self, *outputs: torch.Tensor) -> None:
        if all(bool(o.isfinite().all()) for o in outputs):
            return
        where = f" ({self.source})" if self.source else ""
        raise ValueError(
            f"the agent's output is not finite{where}: its weights overflow on these "
            "observations; the file is damaged or the run that wrote it diverged"
        )

    def evaluate(self, x: torch.Tensor, sequences, actions: torch.Tensor):
        """log pi(u | s; xi) of the Gaussian samples ``actions`` and V_g(s; xi) (the hindsight
        rows' behaviour terms; PPO's loss reads the Gaussian itself, `fdo.agents.on_policy.ppo`).
        With ``tanh`` the Jacobian of the squash is left out of the log-probability: it does not
        depend on the weights, so PPO's ratio is the same without it."""
        goal, future = self.split(sequences)
        mean, std = self.actor(x, goal, future)
        return gaussian_log_prob(mean, std, actions), self.critic(x, goal, future)

    @torch.no_grad()
    def act(self, obs, sequences, noise: np.ndarray | None = None):
        """Gaussian samples u, their log-probabilities and V_g(s; xi) for every row (the world
        gets ``to_world(u)``). ``noise`` (standard normal, the caller's generator) samples the
        Gaussian; None acts with its mean."""
        x = self.features(obs)
        goal, future = self.split(sequences)
        mean, std = self.actor(x, goal, future)
        self._check_finite(mean, std)
        if noise is not None:  # drawn on the CPU (the caller's generator), whatever the device
            actions = mean + std * torch.from_numpy(noise).to(mean.device, torch.float32)
        else:
            actions = mean
        logp = gaussian_log_prob(mean, std, actions)
        value = self.critic(x, goal, future)
        return actions.cpu().numpy(), logp.cpu().numpy(), value.cpu().numpy()

    @torch.no_grad()
    def option_value(self, obs, sequences) -> torch.Tensor:
        """V_g(s; xi) with g = xi[0]."""
        return self.critic(self.features(obs), *self.split(sequences))

    @torch.no_grad()
    def sequence_value(self, obs, sequences, target: bool = False) -> torch.Tensor:
        """How good it is to follow xi from s (what the planner maximises and the adversarial
        scheme minimises): V(s; xi) for FDO; V_{xi[0]}(s; xi[1:]) in the No-value ablation;
        for the myopic Option baseline V_{xi[0]}(s) discounted a step per further subgoal, as
        `fdo.agents.DQNAgent.sequence_value`. Empty sequences are worth 0. (``target`` is accepted
        for the planner's signature; an on-policy learner has no lagged nets.)"""
        if self.v is not None:
            return self.v(self.features(obs), as_tensor(sequences, torch.long, self.device))
        return self.first_option_value(obs, sequences)

    @torch.no_grad()
    def first_option_value(self, obs, sequences) -> torch.Tensor:
        """The sequence's worth by its first option's critic alone, V_{xi[0]}(s; xi[1:]) (the
        No-value ablation's ranking; the myopic Option baseline's critic discounted a step per
        further subgoal); empty sequences are worth 0. An FDO agent has it too: the planner's
        ``score q`` ranks by it, to measure what V adds at planning time."""
        seq = as_tensor(sequences, torch.long, self.device)
        x = self.features(obs)
        empty = seq[:, 0] == self.space.pad
        goal = seq[:, 0].clamp(max=self.space.n - 1)
        value = self.critic(x, goal, seq[:, 1:])
        if self.config.myopic:
            rest = (seq[:, 1:] != self.space.pad).sum(1)
            value = value * self.config.gamma ** rest.float()
        return torch.where(empty, torch.zeros_like(value), value)


def ring_layout(env: str) -> tuple[int, int, int]:
    """(start, k, width): where the world of ``env`` keeps one block (a lidar ring) per
    proposition in its observations (ValueError if it has none)."""
    world = make_batch(resolve_env_id(env), 1)
    if not hasattr(world, "subgoal_channels"):
        raise ValueError(f"goal_planes: the world {env!r} has no lidar ring per proposition")
    return tuple(int(v) for v in world.subgoal_channels())


def check_rings(rings, dim: int, k: int, env: str) -> tuple[int, int, int]:
    start, n, width = (int(v) for v in rings)
    if n != k or width < 1 or start < 0 or start + k * width > dim:
        raise ValueError(
            f"goal_planes: rings {(start, n, width)} do not fit {env!r}'s observation of "
            f"{dim} values and {k} propositions"
        )
    return start, n, width
