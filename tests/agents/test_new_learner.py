"""A new learner is one folder and one row of `fdo.agents.LEARNERS`: a throwaway learner (it acts
uniformly at random and never updates) trains, saves, loads and evaluates through the ``fdo``
command with nothing else changed. The folder is this module; the row is added for the test."""

import dataclasses

import numpy as np
import pytest

import fdo.agents
from fdo.agents import Learner, load_agent
from fdo.agents.options.dqn.agent import DQNAgent
from fdo.agents.options.dqn.trainer import DQNTrainer
from tests.cli.helpers import invoke, refused


class RandomActionAgent(DQNAgent):
    """The option agent's nets as they were initialised, under a format tag of its own."""

    FORMAT = "test-random-actions-v1"

    @classmethod
    def formats(cls) -> tuple[str, ...]:
        return (cls.FORMAT,)


class RandomActionTrainer(DQNTrainer):
    """Acts uniformly at random and learns nothing: everything else is the options' loop."""

    def make_agent(self) -> RandomActionAgent:
        return self.build_agent(RandomActionAgent)

    def act(self, obs: np.ndarray, conditions) -> np.ndarray:
        return self.rng.integers(0, self.n_actions, size=len(obs))

    def run_updates(self, before: int) -> None:
        pass


ROW = Learner("random-actions", "options", "discrete", "dqn", RandomActionTrainer,
              RandomActionAgent)  # fmt: skip


@pytest.fixture
def with_row(monkeypatch):
    monkeypatch.setattr(fdo.agents, "LEARNERS", (*fdo.agents.LEARNERS, ROW))


def test_a_throwaway_learner_trains_and_evaluates_through_the_cli(with_row, tmp_path):
    out = tmp_path / "run"
    res = invoke("train", "--env", "letter", "--learner", "random-actions", "--total-steps", 600,
                 "--eval-every", 600, "--eval-episodes", 2, "--out", out)  # fmt: skip
    assert res.exit_code == 0, res.output
    agent = load_agent(out / "agent.pt")
    assert type(agent) is RandomActionAgent and agent.config.learner == "random-actions"
    # it never updated: its nets are those a fresh trainer of the same seed starts with
    fresh = RandomActionTrainer(dataclasses.replace(agent.config)).agent.state_dict()
    assert all((fresh[k] == v).all() for k, v in agent.state_dict().items())
    res = invoke("eval", "--checkpoint", out / "agent.pt", "--tasks", "dnf", "--episodes", 3)
    assert res.exit_code == 0, res.output
    assert "success" in res.output and "optimality" in res.output


def test_a_learner_is_refused_where_it_does_not_train(with_row, tmp_path):
    refused(invoke("train", "--env", "nav1-point", "--learner", "random-actions",
                   "--out", tmp_path / "x"), "discrete actions", "box actions")  # fmt: skip
    refused(invoke("train", "--env", "letter", "--learner", "nosuch", "--out", tmp_path / "y"),
            "unknown learner 'nosuch'", "random-actions")  # fmt: skip
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
