"""LTL tasks through every face: the CLI, the task env, the oracle and the planner."""

import json

import numpy as np
import pytest

from fdo.envs import make_batch, make_task_env
from fdo.envs.grid.oracle import optimal_steps
from fdo.logic import TRUE, parse, parse_task

from .helpers import LETTER, invoke, refused

TASK = "ltl:F (a & (!b U c)) & F d"


def test_the_shipped_letter_agent_runs_an_ltl_task_zero_shot(tmp_path):
    out = tmp_path / "ltl.json"
    res = invoke("eval", "--checkpoint", LETTER, "--tasks", TASK, "--episodes", "30", "--json", out)
    assert res.exit_code == 0, res.output
    episodes = json.loads(out.read_text())["episodes"]
    assert {e["task"] for e in episodes} == {TASK}
    assert np.mean([e["success"] for e in episodes]) >= 0.9
    assert np.mean([e["optimality"] for e in episodes]) >= 0.8
    # any episode replays from its record
    res = invoke("solve", "--replay", out, "--record", "3")
    assert res.exit_code == 0, res.output
    assert "ltl:" in res.output


@pytest.mark.parametrize(
    "args, needles",
    [
        (["eval", "--tasks", "ltl:F zz", "--episodes", "2"], ["'zz'", "a, b, c, d, e"]),
        (["eval", "--tasks", "ltl:a & !a", "--episodes", "2"], ["never be satisfied"]),
        (["eval", "--tasks", "ltl:F (a &", "--episodes", "2"], ["position 10"]),
        (["solve", "--task", "ltl:F zz"], ["'zz'"]),
        (["eval", "--tasks", "ltl2action-until", "--episodes", "2"], ["ltl2action-until", "5"]),
    ],
)
def test_bad_ltl_input_is_refused(args, needles):
    refused(invoke(*args, "--checkpoint", LETTER), *needles)


def test_fdo_task_shows_an_ltl_task_and_refuses_a_bad_one():
    res = invoke("task", "ltl:(F d) & (!f U (d & F b))", "--props", "a,b,c,d,e,f")
    assert res.exit_code == 0, res.output
    assert "4 states" in res.output and "reach d avoid f" in res.output
    refused(invoke("task", "ltl:a & !a"), "never be satisfied")


def test_fdo_task_shows_an_infinite_task():
    pytest.importorskip("spot")
    res = invoke("task", "ltl:GF a & GF b & G !c")
    assert res.exit_code == 0, res.output
    assert "infinite horizon" in res.output and "accepting visit" in res.output
    assert "falsifying c" in res.output and "a → b → a → b" in res.output


def test_an_infinite_task_runs_to_the_horizon_from_the_cli(tmp_path):
    pytest.importorskip("spot")
    out = tmp_path / "patrol.json"
    res = invoke("eval", "--checkpoint", LETTER, "--tasks", "ltl:GF a & GF b & G !c",
                 "--episodes", "4", "--json", str(out))  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "accepting visits" in res.output and "visits / exact maximum" in res.output
    episodes = json.loads(out.read_text())["episodes"]
    for e in episodes:  # to the horizon, no violation, the visits within the exact maximum
        assert e["infinite"] and e["steps"] == 75 and e["outcome"] == "horizon"
        assert 0 <= e["visits"] <= e["max_visits"] and e["max_visits"] > 0
    assert sum(e["visits"] for e in episodes) > 0
    res = invoke("solve", "--checkpoint", LETTER, "--task", "ltl:GF a & GF b & G !c")
    assert res.exit_code == 0, res.output
    assert "accepting visits in 75 steps (exact maximum" in res.output


def test_a_formula_baseline_refuses_ltl_tasks(tmp_path):
    import torch

    from fdo.agents import FormulaAgent, preset

    ckpt = tmp_path / "gcn.pt"
    agent = FormulaAgent(preset("letter", method="gcn-ltl"), (5, 7, 7), 4, tuple("abcde"))
    torch.save(agent.export(), ckpt)
    refused(invoke("eval", "--checkpoint", ckpt, "--tasks", TASK, "--episodes", "2"), "TTL")


def test_task_env_runs_an_ltl_task_and_checks_its_names():
    env = make_task_env("letter", task="ltl:F a")
    env.reset(seed=0)
    assert env.formula != TRUE
    with pytest.raises(ValueError, match="'zz'"):
        make_task_env("letter", task="ltl:F zz")


def test_the_oracle_gives_ltl_and_ttl_the_same_optimum():
    world = make_batch("letter", 20)
    world.reset(seed=5)
    props = world.propositions
    pairs = [
        ("ltl:F (a & F b)", "a ; b"),
        ("ltl:!c U (a & F b)", "(!c U a) ; b"),
        ("ltl:F a | F (b & F c)", "a | (b ; c)"),
    ]
    for ltl, ttl in pairs:
        for b in range(20):
            model = world.tabular(b)
            got = optimal_steps(model, parse_task(ltl, props), 75).steps
            assert got == optimal_steps(model, parse(ttl), 75).steps, (ltl, b)
    # a constraint that TTL cannot write: d never before the very end
    model = world.tabular(0)
    strict = optimal_steps(model, parse_task("ltl:F (a & F b) & !d U b", props), 75).steps
    loose = optimal_steps(model, parse_task("ltl:F (a & F b)", props), 75).steps
    assert strict is None or strict >= loose


def test_deepltl_zone_tasks_build_over_the_pointltl2_world():
    from fdo.logic import TASK_SETS

    world = make_batch("fdo/PointLtl2-v0", 1)
    tasks = TASK_SETS["deepltl-zones"]
    assert len(tasks) == 6
    for text in tasks:
        task = parse_task(text, world.propositions)
        assert task.sequences(), text
    # the last one is met by reaching yellow straight away
    last = parse_task(tasks[-1], world.propositions)
    assert [str(lit) for lit in last.sequences()[0]] == ["yellow"]
