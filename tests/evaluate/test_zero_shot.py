"""Zero-shot evaluation, the eval/solve/demo commands, and training runs with learning curves."""

import json

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from fdo.agents import preset
from fdo.agents.train import Trainer
from fdo.cli.main import app
from fdo.evaluate import evaluate, summarize
from fdo.evaluate.training import train

runner = CliRunner()


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    path = tmp_path_factory.mktemp("ckpt") / "agent.pt"
    trainer = Trainer(preset("letter", buffer_size=1000, seed=1))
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
    s = summarize(records)
    assert s.episodes == 12 and 0 <= s.success[0] <= 1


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
    assert len(data) == 4
    for rec in data:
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
    assert (tmp_path / "demo" / "episode.png").stat().st_size > 0
    assert "optimal steps" in res.output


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
    )
    train(cfg, tmp_path / "run", progress=False)
    files = {p.name for p in (tmp_path / "run").iterdir()}
    assert {"config.json", "progress.csv", "evals.csv", "checkpoint.pt", "agent.pt"} <= files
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
