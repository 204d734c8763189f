"""Planner settings: a flag given wins, then the settings stored with the agent, then the
defaults; every ``--json`` file records what it ran with, and ``fdo solve --replay`` reruns any
of its episodes from the file alone."""

import json

import pytest

from fdo.planner import PlannerConfig

from .helpers import LETTER, ROOM, invoke, refused

SHIPPED = {"score": "q", "symmetric": True}  # what checkpoints/room.pt ships with


@pytest.fixture
def stored(monkeypatch):
    """Make ``load_agent`` hand out agents that carry the given planner settings (as
    ``agent.planner``, read from the checkpoint), whatever the checkpoint holds."""
    import fdo.agents

    real = fdo.agents.load_agent

    def with_settings(settings):
        def load(path, *args, **kwargs):  # the commands pass their --device on
            agent = real(path, *args, **kwargs)
            agent.planner = settings
            return agent

        monkeypatch.setattr(fdo.agents, "load_agent", load)

    return with_settings


def evaluated(tmp_path, name, *flags):
    out = tmp_path / f"{name}.json"
    res = invoke(
        *["eval", "--checkpoint", LETTER, "--tasks", "recursive", "--episodes", "4"],
        *["--seed", "4", "--json", out, *flags],
    )
    assert res.exit_code == 0, res.output
    return res.output, out, json.loads(out.read_text())


def test_the_shipped_room_agent_runs_with_the_planner_it_ships_with():
    from fdo.agents import load_agent

    assert PlannerConfig.for_agent(load_agent(ROOM)) == PlannerConfig(**SHIPPED)
    res = invoke("solve", "--checkpoint", ROOM, "--task", "a", "--seed", "0")
    assert res.exit_code == 0 and "planner: score=q, symmetric=True\n" in res.output, res.output
    res = invoke("solve", "--checkpoint", ROOM, "--task", "a", "--score", "v", "--no-symmetric")
    assert res.exit_code == 0 and "planner: defaults" in res.output, res.output


def test_eval_takes_its_defaults_from_the_agent_and_records_them(tmp_path, stored):
    from fdo.evaluate.zero_shot import file_digest

    stored(None)
    _, _, flagged = evaluated(tmp_path, "flags", "--score", "q", "--symmetric")
    stored(SHIPPED)
    output, _, shipped = evaluated(tmp_path, "shipped")
    assert "planner: score=q, symmetric=True" in output
    assert shipped["settings"] == {
        "checkpoint": LETTER,
        "checkpoint_sha256": file_digest(LETTER),
        "method": "fdo",
        "env": "fdo/Letter-v0",
        "tasks": "recursive",
        "episodes": 4,
        "seed": 4,
        "planner": PlannerConfig(**SHIPPED).to_dict(),
        "fdo": shipped["settings"]["fdo"],
    }
    assert shipped["episodes"] == flagged["episodes"], "stored settings run like the flags"
    _, _, mixed = evaluated(tmp_path, "mixed", "--score", "v")
    assert mixed["settings"]["planner"] == PlannerConfig(score="v", symmetric=True).to_dict()
    _, _, plain = evaluated(tmp_path, "plain", "--score", "v", "--no-symmetric")
    assert plain["settings"]["planner"] == PlannerConfig().to_dict()


def test_solve_and_demo_take_their_defaults_from_the_agent(tmp_path, stored):
    stored(SHIPPED)
    res = invoke("solve", "--checkpoint", LETTER, "--task", "a ; b", "--seed", "3")
    assert res.exit_code == 0 and "planner: score=q, symmetric=True" in res.output, res.output
    res = invoke("solve", "--checkpoint", LETTER, "--task", "a", "--no-symmetric")
    assert res.exit_code == 0 and "planner: score=q\n" in res.output, res.output
    res = invoke("demo", "--checkpoint", LETTER, "--episodes", "1", "--out", tmp_path / "demo")
    assert res.exit_code == 0 and "planner: score=q, symmetric=True" in res.output, res.output
    stored({"score": "best"})
    res = invoke("solve", "--checkpoint", LETTER, "--task", "a")
    refused(res, "stored planner settings", "score must be one of")


def test_replay_runs_an_episode_with_the_settings_of_its_file(tmp_path, stored):
    stored(None)
    _, path, data = evaluated(tmp_path, "eval", "--score", "mean", "--kappa", "0.975")
    stored(SHIPPED)  # the agent's own settings do not override what the evaluation ran with
    for i, rec in enumerate(data["episodes"]):
        res = invoke("solve", "--replay", path, "--record", i)
        assert res.exit_code == 0, res.output
        assert f"replaying episode {i} of {path}: task {rec['task']}, seed {rec['seed']}" in (
            res.output
        )
        assert "planner: kappa=0.975, score=mean\n" in res.output
        assert f"in {rec['steps']} steps (optimum {rec['optimal_steps']})" in res.output
        assert "a different result" not in res.output
    res = invoke("solve", "--replay", path, "--record", 1, "--score", "v")  # a flag still wins
    assert res.exit_code == 0 and "planner: kappa=0.975\n" in res.output, res.output
    refused(invoke("solve", "--replay", path, "--record", 4), "holds episodes 0 to 3")


def test_replay_reads_files_written_before_settings_were_recorded(tmp_path, stored):
    stored(None)
    _, path, data = evaluated(tmp_path, "eval")
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data["episodes"]))  # the old shape: a bare list of records
    refused(invoke("solve", "--replay", old), "which agent?", "records none")
    res = invoke("solve", "--replay", old, "--record", 2, "--checkpoint", LETTER)
    assert res.exit_code == 0, res.output
    assert f"in {data['episodes'][2]['steps']} steps" in res.output
    (tmp_path / "junk.json").write_text('{"a": 1}')
    refused(invoke("solve", "--replay", tmp_path / "junk.json"), "cannot replay")
    refused(invoke("solve", "--replay", tmp_path / "none.json"), "cannot replay")
    refused(invoke("solve"), "give --checkpoint")
    refused(invoke("solve", "--checkpoint", LETTER), "give --task")


def test_readers_of_eval_files_take_both_shapes(tmp_path, capsys):
    from fdo.evaluate.zero_shot import load_records

    _, path, data = evaluated(tmp_path, "eval")
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data["episodes"]))
    assert load_records(path) == (data["settings"], data["episodes"])
    assert load_records(old) == (None, data["episodes"])
    res = invoke("experiment", "paired", "--pairs", f"{path}:{old}")
    assert res.exit_code == 0, res.output
    assert "optimality +0.000 ± 0.000" in res.output


def test_a_formula_baseline_has_no_planner_to_set(tmp_path):
    import torch

    from fdo.agents import FormulaAgent, preset

    ckpt = tmp_path / "gcn.pt"
    agent = FormulaAgent(preset("letter", method="gcn-ltl"), (5, 7, 7), 4, tuple("abcde"))
    torch.save(agent.export(), ckpt)
    refused(invoke("eval", "--checkpoint", ckpt, "--score", "q"), "need an option agent")
    out = tmp_path / "gcn.json"
    res = invoke("eval", "--checkpoint", ckpt, "--episodes", "2", "--json", out)
    assert res.exit_code == 0, res.output
    assert "planner: none (gcn-ltl" in res.output
    assert json.loads(out.read_text())["settings"]["planner"] is None


@pytest.mark.parametrize(
    "flags, named",
    [
        (["--no-stochastic", "--shield-horizon", "5"], "stochastic, shield_horizon"),
        (["--shield-margin", "0.2"], "shield_margin"),
    ],
)
def test_a_grid_agent_refuses_the_continuous_planners_settings(flags, named, tmp_path):
    out = tmp_path / "e.json"
    res = invoke("eval", "--checkpoint", LETTER, "--episodes", "2", "--json", out, *flags)
    refused(res, f"settings {named} are for continuous worlds")
    assert not out.exists()


def test_an_agent_without_v_refuses_the_mean_score(monkeypatch):
    import fdo.agents

    real = fdo.agents.load_agent

    def no_value(path, *args, **kwargs):
        agent = real(path, *args, **kwargs)
        agent.v = None  # as the No-value ablation ships
        return agent

    monkeypatch.setattr(fdo.agents, "load_agent", no_value)
    res = invoke("solve", "--checkpoint", LETTER, "--task", "a", "--score", "mean")
    refused(res, "score='mean'", "has no V")
    res = invoke("solve", "--checkpoint", LETTER, "--task", "a", "--score", "q")
    assert res.exit_code == 0 and "planner: score=q" in res.output, res.output
