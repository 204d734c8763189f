"""A Navigation agent through the command line: eval, solve with a GIF, demo."""

import json

import pytest
import torch

from fdo.agents import PPOAgent, preset
from fdo.envs import make_batch
from fdo.envs.nav import BatchedNavWorld

from .helpers import invoke


def tiny_agent(path):
    world = make_batch("fdo/Nav1-Point-v0", 1)
    agent = PPOAgent(preset("nav1-point"), world.observation_shape, 2, world.propositions)
    torch.save(agent.export(), path)
    return path


@pytest.fixture
def short_episodes(monkeypatch):
    """Episodes of 60 steps: an untrained agent would otherwise run all 1000 of each."""
    init = BatchedNavWorld.__init__

    def short(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.max_episode_steps = 60

    monkeypatch.setattr(BatchedNavWorld, "__init__", short)


def test_eval_solve_and_demo_run_a_navigation_agent(tmp_path, short_episodes):
    ckpt = tiny_agent(tmp_path / "nav.pt")
    out = tmp_path / "eval.json"
    res = invoke("eval", "--checkpoint", ckpt, "--tasks", "green", "--episodes", "2", "--json", out)
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    assert data["settings"]["env"] == "fdo/Nav1-Point-v0" and len(data["episodes"]) == 2
    assert all(e["optimal_steps"] >= 1 for e in data["episodes"])  # the yardstick's bound
    res = invoke(
        "solve", "--checkpoint", ckpt, "--task", "ltl:!blue U green", "--gif", tmp_path / "e.gif"
    )
    assert res.exit_code == 0, res.output
    assert "lower bound" in res.output and (tmp_path / "e.gif").stat().st_size > 1000
    res = invoke(
        "demo", "--checkpoint", ckpt, "--episodes", "1", "--tasks", "green", "--out", tmp_path / "d"
    )
    assert res.exit_code == 0, res.output
    assert (tmp_path / "d" / "episode.png").exists()


def test_an_evaluated_navigation_episode_replays_to_its_result(tmp_path):
    """`fdo eval --json` of the shipped PointLtl2 agent on a DeepLTL task (a batch of two),
    then `fdo solve --replay` of each alone: the same steps, no "different result" (before
    rows were computed apart, the second took 328 steps in the batch and 223 alone)."""
    from pathlib import Path

    ckpt = Path(__file__).resolve().parents[2] / "checkpoints" / "pointltl2.pt"
    task = "ltl:F (green & (!blue U yellow)) & F magenta"
    out = tmp_path / "eval.json"
    res = invoke("eval", "--checkpoint", ckpt, "--tasks", task, "--episodes", "2",
                 "--seed", "1001", "--json", out)  # fmt: skip
    assert res.exit_code == 0, res.output
    for i, rec in enumerate(json.loads(out.read_text())["episodes"]):
        res = invoke("solve", "--replay", out, "--record", i)
        assert res.exit_code == 0, res.output
        assert f"in {rec['steps']} steps" in res.output and "a different result" not in res.output
