"""Training, by learner.

Shared at the top: ``base`` (the loop every learner runs), ``off_policy`` (replay, epsilon,
lagged copies) and ``on_policy`` (rollout, GAE, the PPO loss) layers, ``config`` and ``presets``,
``curriculum``, ``episode`` (eq. 2's rows, HER), ``targets`` (the paper's equations),
``buffer`` (replays), ``rollout``, ``checkpoint`` (the files a run reads and writes), ``export``
(the agent base and agent.pt), ``run`` (the run driver). One subpackage per learner:
``dqn`` (the grid options, Algorithm 1 with DQN), ``ppo`` (the Navigation options, Algorithm 1
with PPO) and ``formula`` (the A.4 baselines, DQN on grids and PPO on Navigation).
"""

from fdo.agents.base import TrainingError
from fdo.agents.checkpoint import CHECKPOINT_FORMAT, CheckpointError, newer_format, read_safely
from fdo.agents.config import FORMULA_METHODS, TrainConfig
from fdo.agents.dqn.agent import Agent
from fdo.agents.formula.agent import FORMAT as FORMULA_AGENT_FORMAT
from fdo.agents.formula.agent import FormulaAgent
from fdo.agents.formula.ppo_agent import FORMAT as FORMULA_PPO_AGENT_FORMAT
from fdo.agents.formula.ppo_agent import FormulaPPOAgent
from fdo.agents.ppo.agent import FORMAT as PPO_AGENT_FORMAT
from fdo.agents.ppo.agent import PPOAgent
from fdo.agents.presets import TRAIN_PRESETS, preset
from fdo.nets.device import resolve_device

AnyAgent = Agent | FormulaAgent | PPOAgent | FormulaPPOAgent

AGENT_CLASSES = {
    FORMULA_AGENT_FORMAT: FormulaAgent,
    PPO_AGENT_FORMAT: PPOAgent,
    FORMULA_PPO_AGENT_FORMAT: FormulaPPOAgent,
}
"""The agent class of each ``agent.pt`` format tag (any other: the option agent, ``Agent``)."""


def agent_from_export(data, device=None) -> AnyAgent:
    """The agent of an exported dict (``agent.pt``'s content), of whichever kind it is, on
    ``device`` (``auto``, ``cpu``, ``cuda``, ``cuda:N``; None, the CPU): built on the CPU, then
    moved."""
    device = resolve_device(device)
    kind = data.get("format") if isinstance(data, dict) else None
    newer = newer_format(kind, (*AGENT_CLASSES, *Agent.formats()))
    if newer:
        raise ValueError(newer)
    return AGENT_CLASSES.get(kind, Agent).from_export(data).to(device)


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
    "FORMULA_METHODS",
    "TRAIN_PRESETS",
    "Agent",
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
