"""Training, by learner: the run's frame at the top, one room per learner layer and per method.

At the top: ``base`` (the loop every learner runs), ``config`` (`TrainConfig`, its learners'
sections in their rooms) and ``presets``, ``fields`` (what the sections share), ``run`` (the run
driver), ``checkpoint`` (the files a run reads and writes) and ``export`` (the agent base and
agent.pt), and here `LEARNERS`, the one registry of learners.

Learner layers: ``off_policy`` (the layer, replay, the ``dqn`` section) and ``on_policy`` (the
layer, rollout, GAE, the clipped surrogate and the PPO update, the Gaussian base, the ``ppo``
section). Methods: ``options`` (Algorithm 1: episodes and HER, subgoals, curriculum, eq. 2 and
eq. 4 targets, and its two learners ``options.dqn`` on the grids and ``options.ppo`` on
Navigation) and ``formula`` (the A.4 baselines, a DQN and a PPO on one task MDP).
"""

from dataclasses import dataclass

from fdo.agents.base import TrainingError
from fdo.agents.checkpoint import (
    CHECKPOINT_FORMAT,
    EXTENDABLE_FIELDS,
    RUNTIME_FIELDS,
    CheckpointError,
    check_world,
    config_diff,
    newer_format,
    read_safely,
    read_trainer_file,
)
from fdo.agents.config import FORMULA_METHODS, TrainConfig
from fdo.agents.formula.agent import FormulaAgent
from fdo.agents.formula.dqn import FormulaTrainer
from fdo.agents.formula.ppo import FormulaPPOTrainer
from fdo.agents.formula.ppo_agent import FormulaPPOAgent
from fdo.agents.options.dqn.agent import DQNAgent
from fdo.agents.options.dqn.trainer import DQNTrainer
from fdo.agents.options.ppo.agent import PPOAgent
from fdo.agents.options.ppo.trainer import PPOTrainer
from fdo.agents.presets import TRAIN_PRESETS, preset
from fdo.nets.device import resolve_device

AnyAgent = DQNAgent | FormulaAgent | PPOAgent | FormulaPPOAgent


@dataclass(frozen=True)
class Learner:
    """One row of `LEARNERS`: the learner of a family of methods on a kind of action space."""

    name: str
    """What ``TrainConfig.learner`` (``fdo train --learner``) calls it."""
    methods: str
    """``"options"`` (fdo, option and the ablations) or ``"formula"`` (gcn-ltl, gru-ltl)."""
    actions: str
    """The worlds' ``action_kind``: ``"discrete"`` or ``"box"``."""
    section: str
    """The `TrainConfig` section it reads (``dqn`` or ``ppo``)."""
    trainer: type
    """Its `BaseTrainer`, built as ``trainer(config, device)``."""
    agent: type
    """Its agent: ``agent.FORMAT`` tags agent.pt, ``agent.EXECUTOR`` picks how it executes
    tasks (`fdo.evaluate.zero_shot.make_policy`)."""

    @property
    def format(self) -> str:
        return self.agent.FORMAT

    @property
    def executor(self) -> str:
        return self.agent.EXECUTOR


LEARNERS = (
    Learner("dqn-options", "options", "discrete", "dqn", DQNTrainer, DQNAgent),
    Learner("ppo-options", "options", "box", "ppo", PPOTrainer, PPOAgent),
    Learner("dqn-formula", "formula", "discrete", "dqn", FormulaTrainer, FormulaAgent),
    Learner("ppo-formula", "formula", "box", "ppo", FormulaPPOTrainer, FormulaPPOAgent),
)
"""Every learner: what `fdo.agents.run` trains a config with (the one its ``learner`` names,
else the first for its method's family and world's actions), what the agent loader builds from
a file's format tag, and what the evaluation executes with. A new learner is a folder and a row
here (docs/architecture.md, "Where to add")."""


def learner_for(config: TrainConfig) -> Learner:
    """The row that trains ``config``: the one its ``learner`` names, else the first of its
    method's family on its world's actions. ``ValueError`` for a name no row has, or a row of
    another family or action kind."""
    methods = "formula" if config.is_formula else "options"
    actions = "box" if config.on_policy else "discrete"
    if config.learner is not None:
        named = {row.name: row for row in LEARNERS}
        row = named.get(config.learner)
        if row is None:
            raise ValueError(f"unknown learner {config.learner!r}; known: {', '.join(named)}")
        if (row.methods, row.actions) != (methods, actions):
            raise ValueError(
                f"learner {row.name!r} trains the {row.methods} methods in worlds of "
                f"{row.actions} actions; {config.method!r} on {config.env!r} is of the "
                f"{methods} methods, in a world of {actions} actions"
            )
        return row
    for row in LEARNERS:
        if (row.methods, row.actions) == (methods, actions):
            return row
    raise ValueError(f"no learner trains {config.method!r} in a world of {actions} actions")


def load_trainer(path, config: TrainConfig | None = None, device=None):
    """Load a resumable checkpoint; if ``config`` is given it must equal the saved one, except
    for the fields that say how the run executes (``RUNTIME_FIELDS``) and its budget
    ``total_steps``, which may grow or shrink to no less than the steps already taken (extending
    a finished run). Epsilon's schedule is a fraction of ``total_steps``: a new budget re-times
    it from the resume on (no change once both schedules have reached ``eps_final``).
    ``device`` (``auto``, ``cpu``, ``cuda``, ``cuda:N``; None, the CPU) is where the trainer
    goes on, whatever device wrote the file: it is read onto the CPU, then the weights and the
    optimiser's state move there."""
    device = resolve_device(device)  # a GPU that is not here: refused before the file is read
    data = read_trainer_file(path)
    try:
        check_world(data["config"].get("env"))
    except CheckpointError as err:
        raise CheckpointError(f"{path}: {err}") from None
    try:
        saved = TrainConfig.from_dict(data["config"])
    except (TypeError, ValueError) as err:
        raise CheckpointError(f"{path}: corrupt fdo training checkpoint ({err})") from None
    steps = int(data["state"].get("stats", {}).get("env_steps", 0))
    if config is not None:
        diff = config_diff(saved, config, ignore=EXTENDABLE_FIELDS)
        if diff:
            raise CheckpointError(f"{path} was written by another config: " + "; ".join(diff))
        reach = -(-config.total_steps // config.num_envs) * config.num_envs  # a run's end
        if reach < steps:  # (a budget no multiple of the worlds ends at the next multiple)
            raise CheckpointError(
                f"{path} has already taken {steps:,} steps: "
                f"total_steps {config.total_steps:,} is less"
            )
        for name in RUNTIME_FIELDS | EXTENDABLE_FIELDS:
            setattr(saved, name, getattr(config, name))
    trainer = learner_for(saved).trainer(saved, device)
    try:
        trainer.load_state_dict(data["state"])
    except (KeyError, TypeError, ValueError, IndexError, RuntimeError) as err:
        raise CheckpointError(
            f"{path}: corrupt fdo training checkpoint ({type(err).__name__}: {err})"
        ) from None
    return trainer


def agent_classes() -> dict[str, type]:
    """The agent class of each ``agent.pt`` format tag (its own and the older ones it reads),
    from the rows of `LEARNERS` as they are now."""
    return {tag: row.agent for row in LEARNERS for tag in row.agent.formats()}


def agent_from_export(data, device=None) -> AnyAgent:
    """The agent of an exported dict (``agent.pt``'s content), of whichever kind it is, on
    ``device`` (``auto``, ``cpu``, ``cuda``, ``cuda:N``; None, the CPU): built on the CPU, then
    moved."""
    device = resolve_device(device)
    kind = data.get("format") if isinstance(data, dict) else None
    classes = agent_classes()
    newer = newer_format(kind, (*classes, *DQNAgent.formats()))
    if newer:
        raise ValueError(newer)
    return classes.get(kind, DQNAgent).from_export(data).to(device)


def load_agent(path, device=None) -> AnyAgent:
    """An agent from ``agent.pt`` (weights only) or a resumable ``checkpoint.pt``. Files are
    read weights-only (they cannot run code); anything else is a ValueError naming the file.
    ``device`` (``auto``, ``cpu``, ``cuda``, ``cuda:N``; None, the CPU) is where its nets go,
    whatever device wrote the file (it is read onto the CPU, then moved); evaluating it
    (`fdo.evaluate.evaluate`) runs the nets there. A GPU that is not here is a ValueError
    (`fdo.nets.device.DeviceError`)."""
    device = resolve_device(device)  # refused before the file is read
    data = read_safely(path)
    tag = data.get("format") if isinstance(data, dict) else None
    newer = newer_format(tag, (CHECKPOINT_FORMAT,))
    if newer:
        raise CheckpointError(f"{path}: {newer}")
    if isinstance(data, dict) and data.get("format") == CHECKPOINT_FORMAT:
        state = data.get("state")
        data = state.get("agent") if isinstance(state, dict) else None
    try:
        agent = agent_from_export(data, device)
    except ValueError as err:
        raise CheckpointError(f"{path}: {err}") from None
    agent.source = str(path)  # named when its output is not finite
    return agent


__all__ = [
    "LEARNERS",
    "Learner",
    "learner_for",
    "load_trainer",
    "FORMULA_METHODS",
    "TRAIN_PRESETS",
    "DQNAgent",
    "CheckpointError",
    "FormulaAgent",
    "FormulaPPOAgent",
    "PPOAgent",
    "TrainConfig",
    "TrainingError",
    "agent_from_export",
    "load_agent",
    "preset",
]
