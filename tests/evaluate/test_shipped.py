"""The checkpoints the README runs load with this code and solve unseen tasks."""

from pathlib import Path

import pytest
import torch

from fdo.agents import load_agent
from fdo.envs import resolve_env_id
from fdo.evaluate import evaluate, summarize

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("name", "least"), [("letter", 0.9), ("room", 0.8)])
def test_shipped_checkpoint_solves_unseen_tasks(name, least):
    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / f"{name}.pt")
    assert agent.config.env.startswith(name)  # checkpoints are named after their world
    assert agent.kappa is not None  # calibrated when it was saved
    env_id = resolve_env_id(agent.config.env)
    s = summarize(evaluate(agent, env_id, "dnf", episodes=10, seed=99))
    assert s.success[0] >= least
