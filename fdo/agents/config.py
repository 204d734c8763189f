"""Training configuration. Defaults are the paper's Table 2 (deep Q-learning in Letter and Room);
presets hold the per-world values of that table and the budgets this project trains with.

Where the paper leaves a choice open, the field says what we chose; the measurements behind a
choice are in docs/agent.md, the learners' pages docs/methods/*.md and docs/decisions.md,
beside the setting's name.
"""

from __future__ import annotations

import dataclasses
import json
import math
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from fdo.agents.fields import check_user_world, episode_limit, trains_on_policy, widths_check
from fdo.agents.fields import has_type as _has_type
from fdo.agents.off_policy.config import DQN_FIELDS, DQNConfig
from fdo.agents.on_policy.config import PPO_FIELDS, PPOConfig
from fdo.logic.ttl.sampling import family_sampler

SECTIONS = {"dqn": DQNConfig, "ppo": PPOConfig}
"""The learners' sections of a config, by name."""

Method = Literal["fdo", "option", "gcn-ltl", "gru-ltl"]
FORMULA_METHODS = ("gcn-ltl", "gru-ltl")

EVAL_FIELDS = ("eval_every", "eval_episodes", "eval_tasks", "eval_seed", "checkpoint_every",
               "snapshot_every")  # fmt: skip
"""Evaluation during training and the files a run keeps."""
"""The formula-conditioned baselines of A.4, which have no options: a DQN on the grids
(``fdo.agents.formula.dqn``), PPO in the continuous worlds (``fdo.agents.formula.ppo``)."""
Encoder = Literal["gcn", "gru"]

MAX_EVAL_EPISODES = 100_000
"""The most episodes per task family of an evaluation (``eval_episodes``; ``fdo eval``'s cap)."""
MAX_CANDIDATES = 1024
"""The most candidate sequences drawn per episode start (``n_candidates``)."""


@dataclass(init=False)
class TrainConfig:
    """A run's settings: the fields every learner reads, and the section of the learner its
    world trains with (``dqn`` on the grids, ``ppo`` on the continuous worlds; the other is
    None). ``TrainConfig(**values)`` takes the sections' settings by name too
    (``TrainConfig(env="nav1-point", ppo_epochs=10)``); a setting of the other learner is
    refused, naming both."""

    # --- what to train -------------------------------------------------------------------
    env: str = "letter"
    """World preset (letter, letterworld, room, letter10, ...), a registered id, or your own
    Gymnasium env as ``module:Id`` (docs/envs.md, "Your own world")."""
    method: Method = "fdo"
    """'fdo': future-dependent options with V (the paper's method). 'option': the myopic Option
    baseline of A.4 (options ignore the future, no multi-step value function). 'gcn-ltl' /
    'gru-ltl': the A.4 baselines, a DQN Q(s, a; task) on the progressed task through an R-GCN /
    on the unprogressed task through a GRU (no options, HER, V or curriculum); in a continuous
    world a PPO actor-critic pi(a | s; task), V(s; task) on the same inputs."""
    learner: str | None = None
    """The row of `fdo.agents.LEARNERS` that trains the run, by name: ``dqn-options``,
    ``ppo-options``, ``dqn-formula``, ``ppo-formula`` or one added beside them. None: the row
    of the method's family for the world's actions (a grid: DQN; a continuous world: PPO)."""
    encoder: Encoder | None = None
    """Sequence encoder for xi: the chain GCN (paper) or a bidirectional GRU (A.5 ablation).
    None: the method's own (GRU for gru-ltl, GCN otherwise); the formula baselines fix it."""
    use_her: bool | None = None
    """Hindsight relabelling of failed episodes (A.10). False is the No-HER ablation. None: on
    for the option methods; the formula baselines have none (A.4)."""
    use_value: bool | None = None
    """Multi-step value V (A.2). False is the No-value ablation: Q targets at a reached subgoal
    bootstrap from the next option's own critic, and the planner ranks sequences by max_a Q.
    None: on for fdo; the Option and formula baselines have none (A.4)."""
    seed: int = 0

    # --- budget and parallelism ----------------------------------------------------------
    total_steps: int = 10_000_000
    """Environment steps of training (Table 2: 10e6)."""
    num_envs: int = 16
    """Worlds stepped together (batched along axis 0). The paper does not say; this only changes
    throughput, since all hyperparameters below are counted in environment steps."""

    # --- Table 2 -------------------------------------------------------------------------
    v_batch_size: int = 64
    """Batch size for training the planner's value V (Table 2: 'training planner')."""
    gamma: float = 0.99
    max_level: int = 5
    """Curriculum levels K: level k trains subgoal sequences of length k."""
    level_threshold: float = 0.8
    """zeta: advance a level when the recent success rate reaches it (A.10: 80%)."""
    level_window: int = 200
    """Episodes of the current level that make up 'recent' (not in the paper)."""
    reward_final: float = 1.0
    """R_F, paid when the last subgoal is reached."""
    step_cost: float = 0.01
    """c: every step pays -c (docs/envs.md, "Tasks: `TaskEnv`")."""
    fail_reward: float | None = None
    """What the step on which the world fails pays besides -c (FlatWorld: leaving the square;
    your own env: ending on its own); None: -c / (1 - gamma), the return of never succeeding
    (-1 at Table 2's values; DeepLTL pays -1 there), so that no option learns to end a hard
    episode early by failing. The grids never fail. Not in the paper (its worlds never fail)."""
    her_ratio: float = 0.5
    """Fraction of failed episodes relabelled by HER (Table 2: 0.5 Letter, 1.0 Room)."""
    lr: float = 3e-4
    """Adam learning rate (Table 2: 3e-4 Letter, 2e-4 Room)."""
    adam_eps: float = 2e-5
    adam_betas: tuple[float, float] = (0.9, 0.999)

    # --- choices the paper leaves open -----------------------------------------------------
    n_candidates: int = 8
    """N_S: candidate sequences drawn at each episode start; the one with the lowest V(s_0; xi)
    is trained (A.10 adversarial scheme). The paper does not give N_S."""
    p_negated: float = 0.2
    """Probability that a training subgoal is a negated letter (!a); G holds both kinds (A.9)."""
    grad_clip: float = 10.0
    """Gradient-norm clip for both critics (DQN practice; not in the paper)."""
    clip_targets: bool = True
    """Clip the Q and V targets to the returns an option can have, [-c / (1 - gamma), R_F - c],
    as HER does, so that bootstrapping cannot ratchet eq. 2's max above R_F. Not in the paper
    (docs/methods/options-dqn.md, "Target clipping")."""
    goal_planes: int = 0
    """Draw the first ``goal_planes`` subgoals the nets are conditioned on as extra inputs shared
    by all subgoals, so a net sees "my goal" the same way for every letter or colour: on the
    grids, input planes (1 on their cells) for the CNN; on Navigation, the subgoal colour's lidar
    ring (for a negated subgoal, the max over the rings it allows) beside the head's input, in
    the actor, the option critic and V (`fdo.nets.continuous.GoalRings`). Not in the paper (0 =
    its A.9 architecture; docs/methods/options-dqn.md, "Goal planes"; docs/methods/options-ppo.md,
    "Goal rings"). Option: its own only."""
    gcn_steps: int = 8
    """Message-passing rounds of the chain GCN (A.9: T = 8)."""
    hidden: tuple[int, ...] = (64, 64)
    """MLP hidden units (A.9: [64, 64, |A|])."""
    threads: int = 0
    """torch threads; 0 = one per core of this machine."""
    flush_denormal: bool = True
    """Train with subnormal floats (below 1.2e-38) read and written as zero (the CPU's FTZ/DAZ
    modes, `torch.set_flush_denormal`). Adam's moments of weights that get no gradient decay
    into subnormals, whose arithmetic is several times slower on x86 (docs/decisions.md, "Where
    does a PPO update's time go?"). A numerical setting, not a change of method: an update's
    weights agree to float tolerance (tested)."""

    # --- evaluation during training -------------------------------------------------------
    eval_every: int = 100_000
    """Env steps between zero-shot evaluations (learning curve points)."""
    eval_episodes: int = 50
    """Episodes per task family (each of eval_tasks) at each evaluation."""
    eval_tasks: tuple[str, ...] = ("dnf", "recursive")
    """Task families evaluated, one evals.csv row each (on the command line: comma-separated):
    'dnf' and 'recursive' (A.3), 'long:D' (A.6: a DNF of 3 sequences of D distinct letters)."""
    eval_seed: int = 12345
    """Fixed seed of the evaluation layouts and tasks (disjoint from training seeds)."""
    checkpoint_every: int = 250_000
    """Env steps between resumable checkpoints."""
    snapshot_every: int = 0
    """Keep the agent's weights every this many env steps as snapshots/agent-<N>.pt (taken at
    the first step at or past N; 0 = none), to evaluate a run at its intermediate budgets
    (Figure 9's 3M / 5M / 10M) with fdo eval."""

    # --- the learner's own section ----------------------------------------------------------
    dqn: DQNConfig | None = None
    """The DQN's settings (grid worlds); None where the world trains with PPO."""
    ppo: PPOConfig | None = None
    """PPO's settings (continuous worlds); None where the world trains with the DQN."""

    def __init__(self, **values) -> None:
        values = _flatten(values)
        for f in dataclasses.fields(self):
            if f.name not in SECTIONS:
                setattr(self, f.name, values.pop(f.name, f.default))
        given = {name: {k: values.pop(k) for k in list(values) if k in cls.__dataclass_fields__}
                 for name, cls in SECTIONS.items()}  # fmt: skip
        if values:
            raise TypeError(f"unknown config fields: {', '.join(sorted(values))}")
        check_user_world(self.env, self.goal_planes)  # before the sections: a Box user env
        # has no learner yet
        own = "ppo" if self.on_policy else "dqn"
        other = "dqn" if own == "ppo" else "ppo"
        if given[other]:
            learner = "PPO learner" if own == "ppo" else "DQN"
            raise ValueError(
                f"invalid training config: {', '.join(sorted(given[other]))} "
                f"{'belong' if len(given[other]) > 1 else 'belongs'} to the "
                f"{other.upper()} section; the {learner} of {self.env!r} has no such setting"
            )
        setattr(self, own, _build_section(SECTIONS[own], given[own]))
        setattr(self, other, None)
        self.__post_init__()

    @property
    def section(self) -> DQNConfig | PPOConfig:
        """The learner's own section."""
        return self.ppo if self.ppo is not None else self.dqn

    def __post_init__(self) -> None:
        self._check_types()
        c = self
        from fdo.envs.registry import MAX_BATCH

        deepest = episode_limit(c.env)  # a longer sequence can never be completed
        batch = c.dqn.batch_size if c.dqn else None
        checks = {
            "env": (isinstance(c.env, str) and bool(c.env), "a world's name"),
            "seed": (c.seed >= 0, ">= 0"),
            "total_steps": (c.total_steps > 0, ">= 1"),
            "num_envs": (0 < c.num_envs <= MAX_BATCH, f"in 1..{MAX_BATCH:,}"),
            "v_batch_size": (
                0 < c.v_batch_size <= (batch or c.v_batch_size),
                ">= 1" + (f" and must not exceed batch_size={batch!r}" if batch else ""),
            ),
            "gamma": (0.0 < c.gamma < 1.0, "in (0, 1)"),
            "max_level": (
                1 <= c.max_level <= (deepest or c.max_level),
                ">= 1" + (f" and <= {deepest}, the episode limit of {c.env}" if deepest else ""),
            ),
            "level_threshold": (0.0 < c.level_threshold <= 1.0, "in (0, 1]"),
            "level_window": (c.level_window >= 1, ">= 1"),
            "reward_final": (c.reward_final > 0, "> 0"),
            "step_cost": (c.step_cost >= 0, ">= 0"),
            "fail_reward": (
                c.fail_reward is None or math.isfinite(c.fail_reward) and c.fail_reward <= 0,
                "None or a finite number <= 0",
            ),
            "her_ratio": (0.0 <= c.her_ratio <= 1.0, "in [0, 1]"),
            "lr": (c.lr > 0, "> 0"),
            "adam_eps": (c.adam_eps > 0, "> 0"),
            "adam_betas": (
                len(c.adam_betas) == 2 and all(0 <= b < 1 for b in c.adam_betas),
                "two numbers in [0, 1)",
            ),
            "n_candidates": (
                1 <= c.n_candidates <= MAX_CANDIDATES,
                f"in 1..{MAX_CANDIDATES}",
            ),
            "p_negated": (0.0 <= c.p_negated < 1.0, "in [0, 1)"),
            "grad_clip": (c.grad_clip > 0, "> 0"),
            "goal_planes": (
                0 <= c.goal_planes <= c.max_level + 1,
                f"in 0..{c.max_level + 1} (max_level + 1)",
            ),
            "gcn_steps": (c.gcn_steps >= 1, ">= 1"),
            "hidden": widths_check(c.hidden),
            "threads": (c.threads >= 0, ">= 0 (0: one per core)"),
            "eval_every": (c.eval_every > 0, ">= 1"),
            "eval_episodes": (
                1 <= c.eval_episodes <= MAX_EVAL_EPISODES,
                f"in 1..{MAX_EVAL_EPISODES:,}, as for fdo eval",
            ),
            "eval_seed": (c.eval_seed >= 0, ">= 0"),
            "checkpoint_every": (c.checkpoint_every > 0, ">= 1"),
            "snapshot_every": (c.snapshot_every >= 0, ">= 0 (0: none)"),
            **c.section.checks(),
        }
        bad = [(name, why) for name, (ok, why) in checks.items() if not ok]
        if bad:
            flat = self.flat()
            raise ValueError(
                "invalid training config: "
                + "; ".join(f"{name}={flat[name]!r} must be {why}" for name, why in bad)
            )
        if self.method not in ("fdo", "option", *FORMULA_METHODS):
            raise ValueError(
                f"unknown method {self.method!r}: use 'fdo', 'option', 'gcn-ltl' or 'gru-ltl'"
            )
        if self.encoder not in (None, "gcn", "gru"):
            raise ValueError(f"unknown encoder {self.encoder!r}: use 'gcn' or 'gru'")
        self._check_eval_tasks()
        self._resolve_method_flags()
        if self.on_policy:
            self._check_on_policy()

    def _check_on_policy(self) -> None:
        """A continuous world trains with PPO (options: ``fdo.agents.options.ppo``; GCN-LTL /
        GRU-LTL: ``fdo.agents.formula.ppo``): its rollout must split evenly over the worlds."""
        if self.ppo.ppo_steps % self.num_envs:
            raise ValueError(
                f"invalid training config: ppo_steps={self.ppo.ppo_steps} is not a multiple of "
                f"num_envs={self.num_envs} (a rollout is ppo_steps / num_envs steps of every "
                "world)"
            )
        if self.is_formula and self.goal_planes:
            raise ValueError(
                f"invalid training config: goal_planes={self.goal_planes}: {self.method} reads "
                "the formula, not subgoals, so there are no subgoal rings to draw"
            )

    def _resolve_method_flags(self) -> None:
        """What the baselines are (A.4): the Option baseline has no multi-step value; the formula
        baselines have no V and no HER, and their method fixes the encoder. A flag left None
        takes the method's value; a flag set against the method is refused, not overridden."""
        own = dict(
            use_value=self.method == "fdo",
            use_her=self.method not in FORMULA_METHODS,
            encoder="gru" if self.method == "gru-ltl" else "gcn",
        )
        fixed = {"use_value": self.method != "fdo", "use_her": self.is_formula}
        fixed["encoder"] = self.is_formula
        for name, value in own.items():
            given = getattr(self, name)
            if given is None:
                setattr(self, name, value)
            elif fixed[name] and given != value:
                raise ValueError(
                    f"invalid training config: method {self.method!r} fixes {name}={value!r} "
                    f"(A.4: {_WHY[name]}); {name}={given!r} contradicts it"
                )

    def _check_types(self) -> None:
        """Every field has its declared type (a float field takes an int), and every number is
        finite: a config from JSON or --set cannot smuggle in a string or a NaN."""
        for holder in (self, self.section):
            hints = typing.get_type_hints(type(holder))
            for f in dataclasses.fields(holder):
                if f.name in ("method", "encoder", "eval_tasks", *SECTIONS):  # checked by name
                    continue
                _check_type(f.name, getattr(holder, f.name), hints[f.name])

    # ------------------------------------------------------------------ what the method is
    @property
    def is_formula(self) -> bool:
        """A formula-conditioned baseline (GCN-LTL, GRU-LTL): no options."""
        return self.method in FORMULA_METHODS

    @property
    def has_future(self) -> bool:
        """Options are conditioned on the subgoals after their own (FDO, No-value, No-HER)."""
        return self.method == "fdo"

    @property
    def myopic(self) -> bool:
        """The Option baseline: each option is paid R_F for its own subgoal and ends there."""
        return self.method == "option"

    @property
    def failure_reward(self) -> float:
        """``fail_reward``, or its default -c / (1 - gamma)."""
        if self.fail_reward is not None:
            return float(self.fail_reward)
        return -self.step_cost / (1.0 - self.gamma) if self.gamma < 1 else -1.0

    @property
    def has_value(self) -> bool:
        """A multi-step value V(s; xi) is learned (eq. 2-3)."""
        return bool(self.use_value)

    @property
    def on_policy(self) -> bool:
        """The world has continuous (Box) actions (its ``action_kind``), so a PPO learner trains
        it (the rows of `fdo.agents.LEARNERS` for ``box``), not the DQN."""
        return trains_on_policy(self.env)

    @property
    def progresses_task(self) -> bool:
        """The formula baseline conditions on the progressed task (GCN-LTL), not the given one."""
        return self.method == "gcn-ltl"

    def _check_eval_tasks(self) -> None:
        tasks = self.eval_tasks
        if isinstance(tasks, str):  # "long:4,long:6", as --set KEY=VALUE gives it
            tasks = tasks.split(",")
        tasks = tuple(t.strip() if isinstance(t, str) else t for t in tasks)
        if not tasks:
            raise ValueError("invalid training config: eval_tasks names no task family")
        for task in tasks:
            if not isinstance(task, str):
                raise ValueError(f"invalid training config: eval_tasks entry {task!r}")
            try:
                family_sampler(task)
            except ValueError as err:
                raise ValueError(f"invalid training config: eval_tasks: {err}") from None
        if len(set(tasks)) < len(tasks):
            raise ValueError(f"invalid training config: eval_tasks repeats a family: {tasks}")
        self.eval_tasks = tasks

    def to_dict(self) -> dict:
        """Plain data: the shared fields, the learner's section as a dict, the other None."""
        return dataclasses.asdict(self)

    def flat(self) -> dict:
        """Every setting of this run by name, the section's beside the shared ones."""
        return _flatten(self.to_dict())

    @classmethod
    def from_dict(cls, data: dict) -> TrainConfig:
        """A config of `to_dict`'s form, or of an older fdo's one flat dict (which also held
        the other learner's settings, at their defaults: those are dropped)."""
        if not isinstance(data, dict):
            raise ValueError(f"a config is a dict of fields, not {type(data).__name__}")
        data = _flatten(data)
        known = {f.name for f in dataclasses.fields(cls)} | set(DQN_FIELDS) | set(PPO_FIELDS)
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown config fields: {', '.join(sorted(unknown))}")
        for key in ("adam_betas", "hidden", "perception_hidden", "eval_tasks"):
            if key in data and isinstance(data[key], list):
                data[key] = tuple(data[key])
        other = DQNConfig if trains_on_policy(data.get("env", cls.env)) else PPOConfig
        for f in dataclasses.fields(other):  # an older file's settings of the other learner
            if f.name in data and _same(data[f.name], f.default):
                del data[f.name]
        return cls(**data)

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=2) + "\n")


def _flatten(values: dict) -> dict:
    """``values`` with its ``dqn`` / ``ppo`` sections (dicts, dataclasses or None) spread into
    plain keys; a key given beside a section overrides the section's."""
    out = {}
    for name in SECTIONS:
        section = values.get(name)
        if dataclasses.is_dataclass(section):
            section = dataclasses.asdict(section)
        if section is not None and not isinstance(section, dict):
            raise ValueError(f"invalid training config: {name}={section!r} is no section")
        out.update(section or {})
    out.update({k: v for k, v in values.items() if k not in SECTIONS})
    return out


def _build_section(cls, values: dict):
    try:
        return cls(**values)
    except TypeError as err:
        raise ValueError(f"invalid training config: {err}") from None


def _check_type(name: str, value, tp) -> None:
    if not _has_type(value, tp):
        kind = getattr(tp, "__name__", None) if isinstance(tp, type) else None
        kind = (kind or str(tp).replace("typing.", "")).replace("float", "finite float")
        raise ValueError(f"invalid training config: {name}={value!r} is no {kind}")


def _same(a, b) -> bool:
    return (tuple(a) if isinstance(a, list) else a) == b


_WHY = {
    "use_value": "only fdo learns a multi-step value V",
    "use_her": "the formula baselines have no subgoals to relabel",
    "encoder": "gcn-ltl is the GCN baseline, gru-ltl the GRU one",
}


__all__ = ["DQN_FIELDS", "EVAL_FIELDS", "FORMULA_METHODS", "PPO_FIELDS", "DQNConfig", "PPOConfig",
           "TrainConfig"]  # fmt: skip
