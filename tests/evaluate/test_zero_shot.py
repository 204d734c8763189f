"""Zero-shot evaluation, the eval/solve/demo commands, and training runs with learning curves."""

import json

import imageio.v3 as iio
import numpy as np
import pytest
import torch
from typer.testing import CliRunner

import fdo
from fdo.agents import TrainConfig, preset
from fdo.agents.options.dqn.trainer import DQNTrainer
from fdo.agents.run import train as run_training
from fdo.cli.config_options import overrides
from fdo.cli.main import app
from fdo.cli.train_cmd import CONFIG_CLASSES
from fdo.evaluate import evaluate, evaluate_trainer, summarize, task_sampler
from fdo.evaluate.zero_shot import file_digest
from fdo.logic import decompose, depth, parse
from fdo.planner import PlannerConfig

runner = CliRunner()


def train(*args, **kw):
    """A run with its zero-shot learning curve, as ``fdo train`` starts one."""
    return run_training(*args, evaluator=evaluate_trainer, **kw)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    path = tmp_path_factory.mktemp("ckpt") / "agent.pt"
    trainer = DQNTrainer(preset("letter", buffer_size=1000, seed=1))
    torch.save(trainer.agent.export(), path)
    return path


def test_records_are_scored_against_the_oracle(checkpoint):
    from fdo.agents import load_agent

    agent = load_agent(checkpoint)
    records = evaluate(agent, "fdo/Letter-v0", "dnf", episodes=12, seed=5, batch=6)
    assert len(records) == 12
    for r in records:
        assert r.optimal_steps >= 1
        if r.success:
            assert r.steps >= r.optimal_steps, "no agent beats the exact optimum"
            assert 0 < r.optimality <= 1
        else:
            assert r.optimality == 0
    again = evaluate(agent, "fdo/Letter-v0", "dnf", episodes=12, seed=5, batch=12)
    assert [r.to_json() for r in again] == [r.to_json() for r in records], "seeded and batch-free"
    s = summarize(records)  # means and normal 95% half-widths of the records, worked out here
    n = len(records)
    for (mean, half), values in [
        (s.success, [float(r.success) for r in records]),
        (s.steps, [float(r.steps) for r in records]),
        (s.optimality, [r.optimality for r in records]),
        (s.episode_return, [r.episode_return for r in records]),
    ]:
        m = sum(values) / n
        sd = (sum((v - m) ** 2 for v in values) / (n - 1)) ** 0.5
        assert mean == pytest.approx(m) and half == pytest.approx(1.96 * sd / n**0.5)
    assert s.episodes == 12
    assert s.episode_return[0] == pytest.approx(
        np.mean([-0.01 * r.steps + r.success for r in records])
    ), "return: -c per step, R_F on success"


def test_eval_command_writes_every_episode(checkpoint, tmp_path):
    out = tmp_path / "eval.json"
    res = runner.invoke(
        app,
        [
            "eval",
            "--checkpoint",
            str(checkpoint),
            "--tasks",
            "a ; (b | c)",
            "--episodes",
            "4",
            "--seed",
            "2",
            "--json",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "optimality" in res.output
    data = json.loads(out.read_text())
    assert data["settings"] == {
        "checkpoint": str(checkpoint),
        "checkpoint_sha256": file_digest(checkpoint),
        "method": "fdo",
        "env": "fdo/Letter-v0",
        "tasks": "a ; (b | c)",
        "episodes": 4,
        "seed": 2,
        "planner": PlannerConfig().to_dict(),
        "fdo": fdo.__version__,
    }
    assert len(data["episodes"]) == 4
    for rec in data["episodes"]:
        assert {"task", "seed", "success", "steps", "optimal_steps", "return"} <= set(rec)
        assert rec["task"] == "a ; (b | c)"


def test_eval_command_rejects_bad_input(checkpoint, tmp_path):
    res = runner.invoke(app, ["eval", "--checkpoint", str(checkpoint), "--tasks", "a ; (b"])
    assert res.exit_code == 2 and "bad task formula" in res.output
    bad = tmp_path / "bad.pt"
    bad.write_text("garbage")
    res = runner.invoke(app, ["eval", "--checkpoint", str(bad)])
    assert res.exit_code == 2 and "not a readable fdo checkpoint" in res.output


def test_solve_and_demo_draw_the_episode(checkpoint, tmp_path):
    gif = tmp_path / "solve.gif"
    res = runner.invoke(
        app,
        [
            "solve",
            "--checkpoint",
            str(checkpoint),
            "--task",
            "a ; b",
            "--seed",
            "3",
            "--gif",
            str(gif),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "plan a -> b" in res.output and gif.stat().st_size > 0
    res = runner.invoke(
        app,
        [
            "demo",
            "--checkpoint",
            str(checkpoint),
            "--episodes",
            "2",
            "--out",
            str(tmp_path / "demo"),
        ],
    )
    assert res.exit_code == 0, res.output
    picture = iio.imread(tmp_path / "demo" / "episode.png")
    assert picture.shape[1] >= 600  # readable: scaled up, with the task as its title
    assert "optimal steps" in res.output


def test_solve_replays_an_eval_episode_with_the_same_planner_options(tmp_path):
    from pathlib import Path

    ckpt = Path(__file__).resolve().parents[2] / "checkpoints" / "letter.pt"
    out = tmp_path / "eval.json"
    options = ["--score", "q", "--symmetric", "--kappa", "0.97"]
    res = runner.invoke(
        app,
        ["eval", "--checkpoint", str(ckpt), "--tasks", "recursive", "--episodes", "3"]
        + ["--seed", "4", "--json", str(out)]
        + options,
    )
    assert res.exit_code == 0, res.output
    data = json.loads(out.read_text())
    assert data["settings"]["planner"] == {
        **PlannerConfig().to_dict(),
        "score": "q",
        "symmetric": True,
        "kappa": 0.97,
    }
    for i, rec in enumerate(data["episodes"]):
        res = runner.invoke(
            app,
            ["solve", "--checkpoint", str(ckpt), "--task", rec["task"]]
            + ["--seed", str(rec["seed"])]
            + options,
        )
        assert res.exit_code == 0, res.output
        assert f"in {rec['steps']} steps (optimum {rec['optimal_steps']})" in res.output
        # the file holds the checkpoint, world and planner: no flag to retype
        res = runner.invoke(app, ["solve", "--replay", str(out), "--record", str(i)])
        assert res.exit_code == 0, res.output
        assert f"in {rec['steps']} steps (optimum {rec['optimal_steps']})" in res.output
        assert "score=q, symmetric=True" in res.output and "a different result" not in res.output
    res = runner.invoke(app, ["solve", "--checkpoint", str(ckpt), "--task", "a", "--score", "best"])
    assert res.exit_code == 2 and "score must be one of" in res.output


def test_training_run_writes_its_files_and_resumes(tmp_path):
    cfg = preset(
        "letter",
        total_steps=1200,
        num_envs=8,
        learning_starts=400,
        buffer_size=4000,
        batch_size=32,
        v_batch_size=16,
        q_update_every=16,
        v_update_every=16,
        gcn_steps=1,
        eval_every=600,
        eval_episodes=4,
        checkpoint_every=600,
        snapshot_every=400,
    )
    train(cfg, tmp_path / "run", progress=False)
    files = {p.name for p in (tmp_path / "run").iterdir()}
    assert {"config.json", "progress.csv", "evals.csv", "checkpoint.pt", "agent.pt"} <= files
    snaps = sorted(p.name for p in (tmp_path / "run" / "snapshots").iterdir())
    assert snaps == ["agent-1200.pt", "agent-400.pt", "agent-800.pt"], "and no .tmp left"
    from fdo.agents import load_agent

    first = load_agent(tmp_path / "run" / "snapshots" / "agent-400.pt").state_dict()
    last = load_agent(tmp_path / "run" / "agent.pt").state_dict()
    assert any(not torch.equal(first[k], last[k]) for k in first), "400 steps ago: other weights"
    assert json.loads((tmp_path / "run" / "config.json").read_text())["total_steps"] == 1200
    lines = (tmp_path / "run" / "evals.csv").read_text().splitlines()
    assert lines[0].startswith("env_steps,family") and len(lines) == 1 + 2 * 2
    with pytest.raises(FileExistsError):
        train(cfg, tmp_path / "run", progress=False)
    longer = preset("letter", **{**cfg.to_dict(), "total_steps": 1200})
    trainer = train(longer, tmp_path / "run", resume=True, progress=False)
    assert trainer.stats.env_steps >= 1200


def test_train_command_validates_config(tmp_path):
    res = runner.invoke(app, ["train", "--env", "letter", "--gamma", "2", "--out", str(tmp_path)])
    assert res.exit_code != 0 and "gamma" in res.output
    res = runner.invoke(
        app, ["train", "--env", "nowhere", "--out", str(tmp_path / "x"), "--total-steps", "10"]
    )
    assert res.exit_code != 0


def test_random_layouts_differ_between_episodes(checkpoint):
    from fdo.agents import load_agent

    agent = load_agent(checkpoint)
    records = evaluate(agent, "fdo/Letter-v0", "recursive", episodes=6, seed=0)
    assert len({r.seed for r in records}) == 6
    assert len({r.task for r in records}) > 1
    assert np.isfinite([r.episode_return for r in records]).all()


def test_long_horizon_tasks_are_a_task_spec(checkpoint):
    from fdo.agents import load_agent

    props = tuple("abcdefgh")
    rng = np.random.default_rng(0)
    for d in (1, 4, 8):
        task = task_sampler(f"long:{d}", props)(rng)
        assert depth(task) == d and len(decompose(task)) == 3
    for bad in ("long:x", "long:0", "long:"):
        with pytest.raises(ValueError, match="long:D needs a depth D"):
            task_sampler(bad, props)
    with pytest.raises(ValueError, match="depth 9 needs at least 9 propositions"):
        task_sampler("long:9", props)  # checked when the sampler is made, not at the 1st draw
    agent = load_agent(checkpoint)
    records = evaluate(agent, "fdo/Letter-v0", "long:2", episodes=3, seed=1)
    assert all(depth(parse(r.task)) == 2 and r.optimal_steps >= 2 for r in records)


def test_eval_command_rejects_a_bad_family(checkpoint):
    res = runner.invoke(app, ["eval", "--checkpoint", str(checkpoint), "--tasks", "long:x"])
    assert res.exit_code == 2 and "long:D needs a depth D" in res.output
    res = runner.invoke(app, ["eval", "--checkpoint", str(checkpoint), "--tasks", "long:6"])
    assert res.exit_code == 2 and "depth 6 needs at least 6 propositions" in res.output
    res = runner.invoke(app, ["eval", "--help"])
    assert res.exit_code == 0 and "long:D" in res.output


def test_eval_tasks_config_is_validated_and_round_trips():
    assert TrainConfig().eval_tasks == ("dnf", "recursive")
    cfg = TrainConfig(eval_tasks=["long:4", "dnf"])
    assert cfg.eval_tasks == ("long:4", "dnf")
    assert TrainConfig(eval_tasks="long:4,long:6").eval_tasks == ("long:4", "long:6")  # --set
    back = TrainConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back.eval_tasks == ("long:4", "dnf") and back == cfg
    old = cfg.to_dict()
    del old["eval_tasks"]  # a config.json written before the field existed
    assert TrainConfig.from_dict(old).eval_tasks == ("dnf", "recursive")
    unpickled = TrainConfig()
    del unpickled.__dict__["eval_tasks"]  # a checkpoint pickled before the field existed
    assert (
        unpickled.eval_tasks == ("dnf", "recursive")
        and unpickled.to_dict() == TrainConfig().to_dict()
    )
    for bad, why in [
        (("dnf", "long:x"), "long:D needs a depth D"),
        (("dnf", "a ; b"), "unknown task family 'a ; b'"),
        ((), "names no task family"),
        (("dnf", "dnf"), "repeats a family"),
        ((4,), "eval_tasks entry 4"),
    ]:
        with pytest.raises(ValueError, match=why):
            TrainConfig(eval_tasks=bad)
    assert overrides(CONFIG_CLASSES, {"eval_tasks": "long:4,long:6"}) == {
        "eval_tasks": ("long:4", "long:6")
    }


def test_train_command_takes_eval_tasks(tmp_path):
    res = runner.invoke(app, ["train", "--help"])
    assert res.exit_code == 0 and "--eval-tasks" in res.output
    res = runner.invoke(app, ["train", "--eval-tasks", "long:x", "--out", str(tmp_path / "x")])
    assert res.exit_code != 0 and "eval_tasks" in res.output
    assert not (tmp_path / "x").exists()


def test_training_run_evaluates_long_horizon_tasks(tmp_path):
    cfg = TrainConfig(
        env="letter10",
        total_steps=200,
        num_envs=8,
        learning_starts=100,
        buffer_size=1000,
        batch_size=32,
        v_batch_size=16,
        q_update_every=16,
        v_update_every=16,
        gcn_steps=1,
        n_candidates=2,
        max_level=2,
        eval_every=200,
        eval_episodes=2,
        eval_tasks=("long:3",),
        threads=1,
    )
    with pytest.raises(ValueError, match="depth 9 needs at least 9 propositions"):
        train(TrainConfig(**{**cfg.to_dict(), "eval_tasks": ("long:9",)}), tmp_path / "deep")
    assert not (tmp_path / "deep" / "config.json").exists(), "refused before anything is written"
    train(cfg, tmp_path / "run", progress=False)
    saved = json.loads((tmp_path / "run" / "config.json").read_text())
    assert TrainConfig.from_dict(saved).eval_tasks == ("long:3",)
    rows = (tmp_path / "run" / "evals.csv").read_text().splitlines()
    assert len(rows) == 2 and rows[1].split(",")[:3] == ["200", "long:3", "2"]


def test_train_starts_from_a_runs_config_file(tmp_path):
    tiny = dict(num_envs=4, learning_starts=100, buffer_size=1000, batch_size=16, v_batch_size=8)
    first = preset("letter", total_steps=200, eval_every=200, eval_episodes=1, seed=3, **tiny)
    first.save(tmp_path / "config.json")
    args = ["train", "--config", str(tmp_path / "config.json"), "--out", str(tmp_path / "again")]
    res = runner.invoke(app, [*args, "--total-steps", "300", "--quiet"])
    assert res.exit_code == 0, res.output
    saved = TrainConfig.from_dict(json.loads((tmp_path / "again" / "config.json").read_text()))
    assert saved.to_dict() == {**first.to_dict(), "total_steps": 300}, "the file, then options"
    (tmp_path / "bad.json").write_text('{"gamma": 0.9, "warp": 1}')
    never = str(tmp_path / "x")
    res = runner.invoke(app, ["train", "--config", str(tmp_path / "bad.json"), "--out", never])
    assert res.exit_code == 2 and "warp" in res.output
    (tmp_path / "cut.json").write_text('{"gamma": 0.9')
    res = runner.invoke(app, ["train", "--config", str(tmp_path / "cut.json"), "--out", never])
    assert res.exit_code == 2 and "cannot read config file" in res.output
    assert not (tmp_path / "x").exists()
