"""Option training (paper Algorithm 1): config, agent, replay, HER, curriculum, trainer; and the
formula-conditioned baselines of A.4 (``formula_agent``, ``ltl_dqn``)."""

from fdo.agents.agent import Agent
from fdo.agents.config import FORMULA_METHODS, TRAIN_PRESETS, TrainConfig, preset
from fdo.agents.formula_agent import FORMAT as FORMULA_AGENT_FORMAT
from fdo.agents.formula_agent import FormulaAgent


def load_agent(path) -> Agent | FormulaAgent:
    """An agent from ``agent.pt`` (weights only) or a resumable ``checkpoint.pt``."""
    import torch

    from fdo.agents.train import CHECKPOINT_FORMAT

    try:
        data = torch.load(path, weights_only=False, map_location="cpu")
    except FileNotFoundError:
        raise FileNotFoundError(f"no checkpoint at {path}") from None
    except Exception as err:
        raise ValueError(
            f"{path}: not a readable fdo checkpoint ({type(err).__name__}: {err})"
        ) from None
    if isinstance(data, dict) and data.get("format") == CHECKPOINT_FORMAT:
        return data["trainer"].agent
    formula = isinstance(data, dict) and data.get("format") == FORMULA_AGENT_FORMAT
    try:
        return (FormulaAgent if formula else Agent).from_export(data)
    except (KeyError, TypeError) as err:
        raise ValueError(f"{path}: corrupt fdo checkpoint ({err})") from None
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


__all__ = [
    "FORMULA_METHODS",
    "TRAIN_PRESETS",
    "Agent",
    "FormulaAgent",
    "TrainConfig",
    "load_agent",
    "preset",
]
