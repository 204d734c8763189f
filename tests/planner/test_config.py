"""PlannerConfig: the planner's settings, one typed record stored with agents and eval files."""

import dataclasses
import json
import math
from types import SimpleNamespace

import pytest

from fdo.cli.config_options import field_docs
from fdo.planner import SCORES, OptionPlanner, PlannerConfig

from .test_mpc import StubAgent


def test_defaults_are_the_papers_planner_with_the_traps_closed():
    c = PlannerConfig()
    assert c.to_dict() == {
        "kappa": None,
        "score": "v",
        "symmetric": False,
        "avoid_unsafe": True,
        "avoid_setbacks": True,
        "break_loops": True,
        "stochastic": True,
        "shield_horizon": 20,
        "shield_margin": 0.05,
        "shield_samples": 32,
        "seed": 0,
    }
    assert c.changes() == {} and "defaults" in c.describe()
    assert SCORES == ("v", "q", "mean")


def test_round_trips_through_json():
    c = PlannerConfig(kappa=0.97, score="q", symmetric=True, break_loops=False, seed=3)
    back = PlannerConfig.from_dict(json.loads(json.dumps(c.to_dict())))
    assert back == c
    assert PlannerConfig.from_dict({"score": "mean"}) == PlannerConfig(score="mean")
    assert c.changes() == {
        "kappa": 0.97,
        "score": "q",
        "symmetric": True,
        "break_loops": False,
        "seed": 3,
    }
    assert PlannerConfig(kappa=1).kappa == 1.0 and isinstance(PlannerConfig(kappa=1).kappa, float)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.score = "v"


def test_unknown_fields_are_named():
    with pytest.raises(ValueError, match="unknown planner settings: future_horizon, warp"):
        PlannerConfig.from_dict({"score": "q", "warp": 1, "future_horizon": 0})
    with pytest.raises(ValueError, match="replan_every_step"):
        PlannerConfig.from_dict({"replan_every_step": True})  # removed: measured no better
    with pytest.raises(ValueError, match="mapping"):
        PlannerConfig.from_dict(["score", "q"])


@pytest.mark.parametrize(
    "bad, why",
    [
        (dict(score="max"), "score must be one of v, q, mean"),
        (dict(kappa=math.nan), "kappa must be finite"),
        (dict(kappa=math.inf), "kappa must be finite"),
        (dict(kappa="0.9"), "kappa must be a number"),
        (dict(kappa=True), "kappa must be a number"),
        (dict(symmetric="yes"), "symmetric must be true or false"),
        (dict(avoid_unsafe=1), "avoid_unsafe must be true or false"),
        (dict(seed=-1), "seed must be >= 0"),
        (dict(seed=1.5), "seed must be an integer"),
        (dict(shield_margin=-100), "shield_margin must be >= 0"),
        (dict(shield_margin=-0.01), "shield_margin must be >= 0"),
        (dict(shield_horizon=1_000_000_000), "shield_horizon must be <= 1000, got 1000000000"),
        (dict(shield_samples=1_000_000_000), "shield_samples must be <= 10000, got 1000000000"),
        (dict(shield_horizon=0), "shield_horizon must be an integer >= 1"),
    ],
)
def test_bad_values_are_refused(bad, why):
    with pytest.raises(ValueError, match=why):
        PlannerConfig(**bad)
    with pytest.raises(ValueError, match=why):
        PlannerConfig.from_dict(bad)


def test_every_field_says_what_it_does_in_a_few_lines():
    docs = field_docs(PlannerConfig)
    for f in dataclasses.fields(PlannerConfig):
        assert len(docs.get(f.name, "")) > 40, f"{f.name} has no docstring"
        assert len(docs[f.name]) < 3 * 100, f"{f.name}: 1-3 lines; measurements go to the docs"


def test_the_agents_stored_settings_sit_between_the_defaults_and_the_callers():
    plain = SimpleNamespace()  # an agent saved before planner settings were stored
    assert PlannerConfig.for_agent(plain) == PlannerConfig()
    shipped = SimpleNamespace(planner={"score": "q", "symmetric": True})
    assert PlannerConfig.for_agent(shipped) == PlannerConfig(score="q", symmetric=True)
    assert PlannerConfig.for_agent(shipped, score="v") == PlannerConfig(score="v", symmetric=True)
    assert PlannerConfig.for_agent(SimpleNamespace(planner=None), kappa=0.5).kappa == 0.5
    with pytest.raises(ValueError, match="stored planner settings: unknown planner settings: x"):
        PlannerConfig.for_agent(SimpleNamespace(planner={"x": 1}))
    with pytest.raises(ValueError, match="score must be one of"):
        PlannerConfig.for_agent(shipped, score="best")


def test_the_planner_takes_a_config_only():
    agent = StubAgent()
    assert OptionPlanner(agent).config == PlannerConfig()
    assert OptionPlanner(agent, PlannerConfig(kappa=0.5)).kappa == 0.5
    assert OptionPlanner(agent).kappa == pytest.approx(0.9801, abs=1e-4)  # analytic: no fit
    with pytest.raises(TypeError, match="PlannerConfig"):
        OptionPlanner(agent, {"score": "q"})


@pytest.mark.parametrize(
    "given, named",
    [
        (dict(stochastic=False), "stochastic"),
        (dict(stochastic=False, shield_horizon=5), "stochastic, shield_horizon"),
        (dict(shield_margin=0.2), "shield_margin"),
        (dict(shield_samples=8), "shield_samples"),
    ],
)
def test_a_grid_planner_refuses_the_continuous_worlds_settings(given, named):
    with pytest.raises(ValueError, match=f"settings {named} are for continuous worlds"):
        OptionPlanner(StubAgent(), PlannerConfig(**given))
    OptionPlanner(StubAgent(), PlannerConfig(stochastic=True, shield_horizon=20))  # the defaults


def test_an_agent_without_v_refuses_the_mean_score_and_ranks_by_q():
    agent = StubAgent()
    OptionPlanner(agent, PlannerConfig(score="mean"))  # V and Q: their mean
    agent.v = None  # the No-value ablation
    with pytest.raises(ValueError, match="score='mean' .* has no V"):
        OptionPlanner(agent, PlannerConfig(score="mean"))
    for score in ("v", "q"):
        OptionPlanner(agent, PlannerConfig(score=score))
