"""Option training (paper Algorithm 1): config, agent, replay, HER, curriculum, trainer; and the
formula-conditioned baselines of A.4 (``formula_agent``, ``ltl_dqn``).

``base`` is the loop every learner shares, ``train`` Algorithm 1, ``targets`` the paper's
equations, ``checkpoint`` the files a run reads and writes, ``run`` the run driver.
"""

from fdo.agents.agent import Agent
from fdo.agents.base import TrainingError
from fdo.agents.checkpoint import CHECKPOINT_FORMAT, CheckpointError, read_safely
from fdo.agents.config import FORMULA_METHODS, TRAIN_PRESETS, TrainConfig, preset
from fdo.agents.formula_agent import FORMAT as FORMULA_AGENT_FORMAT
from fdo.agents.formula_agent import FormulaAgent


def agent_from_export(data) -> Agent | FormulaAgent:
    """The agent of an exported dict (``agent.pt``'s content), of whichever kind it is."""
    formula = isinstance(data, dict) and data.get("format") == FORMULA_AGENT_FORMAT
    return (FormulaAgent if formula else Agent).from_export(data)


def load_agent(path) -> Agent | FormulaAgent:
    """An agent from ``agent.pt`` (weights only) or a resumable ``checkpoint.pt``. Files are
    read weights-only (they cannot run code); anything else is a ValueError naming the file."""
    data = read_safely(path)
    if isinstance(data, dict) and data.get("format") == CHECKPOINT_FORMAT:
        state = data.get("state")
        data = state.get("agent") if isinstance(state, dict) else None
    try:
        return agent_from_export(data)
    except ValueError as err:
        raise CheckpointError(f"{path}: {err}") from None


__all__ = [
    "FORMULA_METHODS",
    "TRAIN_PRESETS",
    "Agent",
    "CheckpointError",
    "FormulaAgent",
    "TrainConfig",
    "TrainingError",
    "agent_from_export",
    "load_agent",
    "preset",
]
