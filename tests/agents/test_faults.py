"""Untrusted files, bad configs and training faults: each ends in a clear error, never in code
run from a file, a traceback or a silently wrong run."""

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from fdo.agents import CheckpointError, TrainConfig, TrainingError, load_agent, load_trainer
from fdo.agents.checkpoint import (
    CHECKPOINT_FORMAT,
    LEGACY_FORMAT,
    convert_legacy_checkpoint,
    save_trainer,
)
from fdo.agents.formula.dqn import FormulaTrainer
from fdo.agents.options.dqn.trainer import DQNTrainer
from fdo.agents.run import run_lock, train
from tests.agents.test_training import run, tiny


class _Evil:
    """Unpickling this runs a shell command that leaves a marker file."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _evil_file(tmp_path, name, **content):
    marker = tmp_path / f"PWNED-{name}"
    path = tmp_path / name
    torch.save({**content, "payload": _Evil(marker)}, path)
    return path, marker


@pytest.mark.parametrize("fmt", ["fdo-agent-v2", CHECKPOINT_FORMAT, LEGACY_FORMAT])
def test_a_checkpoint_that_would_run_code_is_refused_and_runs_nothing(tmp_path, fmt):
    path, marker = _evil_file(tmp_path, "evil.pt", format=fmt)
    with pytest.raises(CheckpointError, match="pickled Python objects"):
        load_agent(path)
    with pytest.raises(CheckpointError, match="fdo convert"):
        load_trainer(path)
    assert not marker.exists()


def test_cli_commands_refuse_a_malicious_checkpoint(tmp_path):
    path, marker = _evil_file(tmp_path, "evil.pt", format="fdo-agent-v2")
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    ckpt, ckpt_marker = _evil_file(run_dir, "checkpoint.pt", format=CHECKPOINT_FORMAT)
    fdo = [sys.executable, "-m", "fdo.cli.main"]
    commands = [
        [*fdo, "eval", "--checkpoint", str(path), "--episodes", "1"],
        [*fdo, "solve", "--checkpoint", str(path), "--task", "a"],
        [*fdo, "train", "--env", "letter", "--out", str(run_dir), "--resume", "--quiet"],
    ]
    for cmd in commands:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert out.returncode == 2, (cmd, out.stderr)
        assert "error:" in out.stderr and "Traceback" not in out.stderr, out.stderr
    assert not marker.exists() and not ckpt_marker.exists()
    assert ckpt.exists()  # nothing lost


def test_junk_under_the_right_format_tag_is_a_clear_error(tmp_path):
    cases = {
        "agent-config": {"format": "fdo-agent-v2", "config": "junk"},
        "agent-fields": {"format": "fdo-agent-v2", "config": {"nope": 1}},
        "agent-weights": {
            "format": "fdo-agent-v2",
            "config": TrainConfig().to_dict(),
            "obs_shape": [5, 7, 7],
            "n_actions": 4,
            "propositions": list("abcde"),
            "state_dict": {"q.x": torch.zeros(2)},
        },
        "trainer-state": {"format": CHECKPOINT_FORMAT, "config": tiny().to_dict(), "state": {}},
        "trainer-none": {"format": CHECKPOINT_FORMAT},
    }
    for name, content in cases.items():
        torch.save(content, tmp_path / name)
        with pytest.raises(ValueError, match="corrupt|not an fdo|do not match"):
            load_agent(tmp_path / name)
        if name.startswith("trainer"):
            with pytest.raises(CheckpointError, match="corrupt"):
                load_trainer(tmp_path / name)
    (tmp_path / "bytes").write_bytes(b"\x80\x02junk")
    with pytest.raises(CheckpointError, match="not a readable"):
        load_agent(tmp_path / "bytes")


def test_an_agent_with_non_finite_weights_is_refused(tmp_path):
    t = DQNTrainer(tiny())
    data = t.agent.export()
    name = next(k for k, v in data["state_dict"].items() if v.is_floating_point())
    data["state_dict"][name] = torch.full_like(data["state_dict"][name], math.nan)
    torch.save(data, tmp_path / "nan.pt")
    with pytest.raises(ValueError, match="not finite"):
        load_agent(tmp_path / "nan.pt")


def test_a_diverging_run_stops_loudly_and_keeps_its_last_good_checkpoint(tmp_path):
    bad = tiny(lr=1e9, learning_starts=64, total_steps=4000, seed=1, checkpoint_every=64)
    with pytest.raises(TrainingError, match="diverged"):
        train(bad, tmp_path / "bad", progress=False)
    ckpt = tmp_path / "bad" / "checkpoint.pt"
    assert ckpt.exists()  # written every 64 steps until the weights went bad
    last_good = load_trainer(ckpt)  # finite (a NaN one is never written), so it loads
    assert 0 < last_good.stats.env_steps < 4000
    load_agent(tmp_path / "bad" / "agent.pt")
    out = subprocess.run(
        [sys.executable, "-m", "fdo.cli.main", "train", "--env", "letter", "--lr", "1e9"]
        + ["--total-steps", "3000", "--num-envs", "8", "--learning-starts", "64"]
        + ["--batch-size", "32", "--v-batch-size", "16", "--buffer-size", "5000"]
        + ["--out", str(tmp_path / "cli"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2 and "diverged" in out.stderr, out.stderr[-2000:]
    assert "Traceback" not in out.stderr


def test_two_runs_in_one_directory_are_refused(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    with run_lock(out):
        with pytest.raises(TrainingError, match="in use by another fdo train"):
            train(tiny(total_steps=200), out, progress=False)
    train(tiny(total_steps=200), out, progress=False)  # free again afterwards


def test_resume_with_logs_but_no_checkpoint_is_refused(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "progress.csv").write_text("env_steps\n100\n")
    with pytest.raises(FileExistsError, match="no checkpoint.pt"):
        train(tiny(total_steps=200), out, resume=True, progress=False)
    assert (out / "progress.csv").read_text() == "env_steps\n100\n"


class _Summary:
    success = episode_return = steps = optimality = (0.5, 0.1)
    episodes = 2


def test_an_error_during_evaluation_saves_first_and_the_resume_redoes_it(tmp_path):
    calls = []

    def flaky(trainer, episodes):
        calls.append(trainer.stats.env_steps)
        if len(calls) == 2:
            raise RuntimeError("evaluation broke")
        return {family: _Summary() for family in trainer.config.eval_tasks}

    cfg = tiny(total_steps=1600, eval_every=400, checkpoint_every=10_000)
    out = tmp_path / "run"
    with pytest.raises(RuntimeError, match="evaluation broke"):
        train(cfg, out, progress=False, evaluator=flaky)
    saved = load_trainer(out / "checkpoint.pt")
    assert saved.stats.env_steps == calls[1]  # saved on the way out, not lost
    train(cfg, out, resume=True, progress=False, evaluator=flaky)
    rows = [int(r["env_steps"]) for r in csv.DictReader((out / "evals.csv").open())]
    assert rows == [s for s in (400, 800, 1200, 1600) for _ in cfg.eval_tasks]


DATA = Path(__file__).resolve().parents[1] / "data"


def test_a_legacy_pickled_checkpoint_is_refused_then_converts_safely(tmp_path):
    """``legacy-trainer-v1.pt`` was written by fdo at 49b3852 (a pickled DQNTrainer at 300 env
    steps); the JSON beside it holds what that fdo's own resume reached at 600 steps."""
    legacy = DATA / "legacy-trainer-v1.pt"
    with pytest.raises(CheckpointError, match="fdo convert"):
        load_trainer(legacy)
    assert convert_legacy_checkpoint(legacy, tmp_path / "new.pt") == "resumable checkpoint"
    cli = [sys.executable, "-m", "fdo.cli.main", "convert", str(legacy), str(tmp_path / "c.pt")]
    done = subprocess.run(cli, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    resumed = load_trainer(tmp_path / "new.pt")
    assert load_trainer(tmp_path / "c.pt").stats.env_steps == resumed.stats.env_steps == 300
    run(resumed, 600)
    want = json.loads((DATA / "legacy-trainer-v1-at-600.json").read_text())
    assert resumed.stats.updates == want["updates"]
    # the same run, continued by today's code (to float rounding: thread counts may differ)
    for p, (total, size) in zip(resumed.agent.parameters(), want["parameter_sums"]):
        x = p.detach().double()
        assert float(x.sum()) == pytest.approx(total, rel=1e-6, abs=1e-6)
        assert float(x.abs().sum()) == pytest.approx(size, rel=1e-6)


def test_converting_a_malicious_legacy_file_runs_nothing(tmp_path):
    path, marker = _evil_file(tmp_path, "evil.pt", format=LEGACY_FORMAT)
    with pytest.raises(CheckpointError, match="known older format"):
        convert_legacy_checkpoint(path, tmp_path / "new.pt")
    cli = [sys.executable, "-m", "fdo.cli.main", "convert", str(path), str(tmp_path / "c.pt")]
    out = subprocess.run(cli, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "error:" in out.stderr and "Traceback" not in out.stderr
    assert not marker.exists() and not (tmp_path / "new.pt").exists()


def test_formula_baseline_resumes_bit_identically_from_plain_data(tmp_path):
    cfg = tiny(method="gcn-ltl", seed=3)
    straight, first = FormulaTrainer(cfg), FormulaTrainer(cfg)
    run(straight, 1600)
    run(first, 800)
    save_trainer(first, tmp_path / "c.pt")
    resumed = load_trainer(tmp_path / "c.pt", cfg)
    assert resumed.tasks == first.tasks and resumed.ep_phi == first.ep_phi
    run(resumed, 1600)
    assert resumed.stats.updates == straight.stats.updates > 0
    for a, b in zip(straight.agent.parameters(), resumed.agent.parameters()):
        assert torch.equal(a, b)


BAD_FIELDS = {
    "lr": [0.0, -1e-3, math.inf, math.nan, "fast"],
    "adam_eps": [0.0, -1e-8],
    "grad_clip": [0.0, math.inf],
    "reward_final": [0.0, math.nan],
    "step_cost": [-0.01, math.inf],
    "gcn_steps": [0, 2.5],
    "hidden": [(), (0, 64), (64.5,)],
    "threads": [-1],
    "eval_every": [0],
    "eval_episodes": [0],
    "level_window": [0],
    "eval_seed": [-1],
    "gamma": [1.0, 0.0],
    "total_steps": [True, 1.5],
    "adam_betas": [(0.9,), (0.9, 1.0)],
}


@pytest.mark.parametrize(
    "name,value", [(k, v) for k, vs in BAD_FIELDS.items() for v in vs], ids=str
)
def test_every_config_field_is_validated_up_front(name, value):
    with pytest.raises(ValueError, match=name):
        TrainConfig(**{name: value})


def test_world_state_round_trips_through_a_weights_only_file(tmp_path):
    from fdo.envs import make_batch

    for env in ("letter", "room-ego"):
        a, b = make_batch(env, 3), make_batch(env, 3)
        a.reset(seed=1)
        a.step(np.array([1, 2, 3]))
        torch.save(a.state_dict(), tmp_path / "w.pt")
        b.reset(seed=99)
        b.load_state_dict(torch.load(tmp_path / "w.pt", weights_only=True))
        for i in range(40):
            acts = np.array([i % 4, (i + 1) % 4, (i * 3) % 4])
            (oa, la), (ob, lb) = a.step(acts), b.step(acts)
            assert np.array_equal(oa, ob) and np.array_equal(la, lb)
            mask = np.array([i % 7 == 0, i % 11 == 0, False])
            assert np.array_equal(a.reset_where(mask), b.reset_where(mask))


@pytest.fixture
def terminal_sigint():
    """SIGINT as a terminal's run has it (Python's KeyboardInterrupt), also when the suite itself
    runs under nohup or ``&``, which start it ignored."""
    import signal

    found = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, found)


@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_a_signal_inside_a_step_finishes_the_step_saves_and_leaves_no_lock(
    tmp_path, monkeypatch, signum, terminal_sigint
):
    import signal

    sig = getattr(signal, signum)
    real_step, seen = DQNTrainer.step, []
    before = signal.getsignal(signal.SIGINT)

    def step(self):
        real_step(self)
        if self.stats.env_steps >= 600 and not seen:  # as if it landed inside an update
            seen.append(self.stats.env_steps)
            os.kill(os.getpid(), sig)
            real_step(self)  # the step goes on to its end before the signal is delivered
            seen.append(self.stats.env_steps)

    monkeypatch.setattr(DQNTrainer, "step", step)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train(tiny(total_steps=5000, checkpoint_every=100_000), out, progress=False)
    assert load_trainer(out / "checkpoint.pt").stats.env_steps == seen[-1]  # nothing lost
    assert not (out / ".lock").exists()
    assert signal.getsignal(signal.SIGINT) is before  # the handler it found, restored
