"""The MPC option planner's settings, one typed record: what ``OptionPlanner`` runs with, what an
agent can ship with (``agent.planner``, a plain dict of these fields) and what ``fdo eval --json``
records, so that an evaluated episode replays with the planner it ran with."""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

Score = Literal["v", "q", "mean"]
SCORES: tuple[str, ...] = ("v", "q", "mean")
"""What can rank the candidate sequences (``PlannerConfig.score``)."""

CONTINUOUS_ONLY: tuple[str, ...] = (
    "stochastic",
    "shield_horizon",
    "shield_margin",
    "shield_samples",
)
"""The settings only the continuous planner reads (its Gaussian options and the shield)."""

MAX_SHIELD_HORIZON = 1000
"""The most env steps the shield predicts a path for (``PlannerConfig.shield_horizon``): 1000
Point steps at full speed are 30 m, far past any zone a robot senses."""
MAX_SHIELD_SAMPLES = 10000
"""The most candidate actions the shield scores per step (``PlannerConfig.shield_samples``)."""


@dataclass(frozen=True)
class PlannerConfig:
    """How the MPC option planner executes a task (Algorithm 2). The defaults are the paper's
    planner plus the two traps that exact progression opens, closed (docs/agent.md)."""

    kappa: float | None = None
    """Unsafe-action threshold: an action is masked when Q_q(s, a; empty) >= kappa for a symbol
    q to avoid. None: the threshold fitted to this agent's critic when it was saved, else the
    analytic midpoint between one and two steps away."""
    score: Score = "v"
    """What ranks the subgoal sequences: 'v' is V(s; xi), as Algorithm 2; 'q' the first
    option's own critic, max_a Q(s, a; xi[1:]) (continuous: V_{xi[0]}(s; xi[1:])), which eq. 4
    trains towards the same return; 'mean' their average. Agents without V rank by 'q' (under 'v'
    too) and refuse 'mean'."""
    symmetric: bool = False
    """Average every Q and V the planner reads over the 8 symmetries of the square grid view
    (not in the paper): cancels the part of the critic's error that is not equivariant, at 8x
    the forward passes. kappa stays the one fitted to the plain critic."""
    avoid_unsafe: bool = True
    """Mask the actions that come too close to a symbol to avoid (Algorithm 2, line 8). False
    lets the options step onto symbols that falsify or set back the task."""
    avoid_setbacks: bool = True
    """Also avoid the symbols after which the shortest accepting sequence gets longer, not only
    those that falsify the task: with a fallback branch a violation sets the task back instead,
    and an agent that walks through it can loop forever. False is the paper's unsafe set."""
    break_loops: bool = True
    """On a repeated (observation, task) pair, which a greedy policy in a deterministic world
    never leaves, act at random among the allowed actions; episodes that do not cycle are
    unaffected."""
    stochastic: bool = True
    """Continuous worlds: act with a sample of the option's Gaussian (as in training; False: with
    its mean, the median of the clipped action). The per-episode seeds make it repeatable."""
    shield_horizon: int = 20
    """Continuous worlds: env steps a candidate action is held for when the shield predicts its
    path (`fdo.planner.continuous`); 20 Point steps at full speed are 0.6 m."""
    shield_margin: float = 0.05
    """Continuous worlds: metres a predicted path must keep outside every zone to avoid."""
    shield_samples: int = 32
    """Continuous worlds: candidate actions drawn from the option's Gaussian (beside its mean
    and the 9 corners, edge midpoints and centre of the action box)."""
    seed: int = 0
    """Seed of the loop-breaking random draws; each episode's own seed is mixed in, so an
    episode acts the same whatever batch it runs in."""

    def __post_init__(self) -> None:
        bad = []
        kappa = self.kappa
        if kappa is not None:
            if isinstance(kappa, bool) or not isinstance(kappa, numbers.Real):
                bad.append(f"kappa must be a number or None, got {kappa!r}")
            elif not math.isfinite(float(kappa)):
                bad.append(f"kappa must be finite, got {kappa!r}")
            else:
                object.__setattr__(self, "kappa", float(kappa))
        if self.score not in SCORES:
            bad.append(f"score must be one of {', '.join(SCORES)}; got {self.score!r}")
        for name in ("symmetric", "avoid_unsafe", "avoid_setbacks", "break_loops", "stochastic"):
            if not isinstance(getattr(self, name), bool):
                bad.append(f"{name} must be true or false, got {getattr(self, name)!r}")
        bounds = (("shield_horizon", MAX_SHIELD_HORIZON), ("shield_samples", MAX_SHIELD_SAMPLES))
        for name, most in bounds:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
                bad.append(f"{name} must be an integer >= 1, got {value!r}")
            elif value > most:
                bad.append(f"{name} must be <= {most}, got {value}")
        margin = self.shield_margin
        if isinstance(margin, bool) or not isinstance(margin, numbers.Real):
            bad.append(f"shield_margin must be a number, got {margin!r}")
        elif not math.isfinite(float(margin)):
            bad.append(f"shield_margin must be finite, got {margin!r}")
        elif margin < 0:
            bad.append(f"shield_margin must be >= 0 (metres outside every zone), got {margin!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral):
            bad.append(f"seed must be an integer, got {self.seed!r}")
        elif self.seed < 0:
            bad.append(f"seed must be >= 0, got {self.seed}")
        else:
            object.__setattr__(self, "seed", int(self.seed))
        if bad:
            raise ValueError("invalid planner settings: " + "; ".join(bad))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping) -> PlannerConfig:
        """The settings of a dict of fields (missing ones take their defaults)."""
        if not isinstance(data, Mapping):
            raise ValueError(f"planner settings must be a mapping of fields, got {data!r}")
        unknown = set(data) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(
                f"unknown planner settings: {', '.join(sorted(map(str, unknown)))} "
                f"(known: {', '.join(f.name for f in dataclasses.fields(cls))})"
            )
        return cls(**data)

    @classmethod
    def for_agent(cls, agent, **given) -> PlannerConfig:
        """The settings an agent runs with: the fields ``given`` (the caller's choice) win over
        the ones stored with the agent (``agent.planner``), which win over the defaults."""
        stored = getattr(agent, "planner", None)
        if stored is None:
            stored = {}
        try:
            base = cls.from_dict(stored)
        except ValueError as err:
            raise ValueError(f"the agent's stored planner settings: {err}") from None
        return cls.from_dict({**base.to_dict(), **given})

    def check_agent(self, agent) -> None:
        """Refuse (``ValueError``) a score the agent cannot rank by: 'mean' averages V(s; xi)
        with the first option's critic, and an agent without V (the No-value ablation, the
        myopic Option baseline) ranks by that critic alone under 'v' or 'q' alike."""
        if self.score == "mean" and getattr(agent, "v", None) is None:
            method = getattr(getattr(agent, "config", None), "method", "this agent")
            raise ValueError(
                f"planner setting score='mean' averages V(s; xi) with the first option's critic, "
                f"but {method} has no V: it ranks sequences by the first option's critic "
                f"(score 'q', or the default 'v', which falls back to it)"
            )

    def changes(self) -> dict:
        """The fields that differ from the defaults."""
        default = PlannerConfig()
        return {k: v for k, v in self.to_dict().items() if getattr(default, k) != v}

    def describe(self) -> str:
        """One line for a terminal: the non-default fields, or that there are none."""
        changed = self.changes()
        if not changed:
            return "defaults (Algorithm 2)"
        return ", ".join(f"{k}={v}" for k, v in changed.items())
