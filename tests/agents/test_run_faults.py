"""The run driver under faults: its directory lock, a resume after an interruption at any point
(a budget that is no multiple of the worlds, a log row cut short), and grid runs that are
stopped (Ctrl-C, SIGTERM) or whose grid process dies."""

import fcntl
import json
import os

import pytest

from fdo.agents import CheckpointError, TrainingError
from fdo.agents.run import run_lock
from tests.evaluate.test_experiments import TINY  # the tiny grid runs of the grid tests


def test_the_lock_is_never_held_twice_when_a_run_ends_while_another_opens_it(tmp_path, monkeypatch):
    """B opens ``.lock`` while A holds it; A ends and C takes the lock before B's flock. B must
    see that the file it locked is no longer the lock, and be refused by C's."""
    out = tmp_path / "run"
    out.mkdir()
    a, c = run_lock(out), run_lock(out)
    a.__enter__()
    real_flock, raced = fcntl.flock, []

    def flock(fh, op):
        if not raced and op & fcntl.LOCK_EX:  # B, between its open and its flock
            raced.append(True)
            a.__exit__(None, None, None)
            c.__enter__()
        return real_flock(fh, op)

    monkeypatch.setattr(fcntl, "flock", flock)
    try:
        with pytest.raises(TrainingError, match="in use"):
            with run_lock(out):
                pass
    finally:
        monkeypatch.setattr(fcntl, "flock", real_flock)
        c.__exit__(None, None, None)
    assert raced
    with run_lock(out):  # free again once C ends
        pass


def test_a_second_grid_touches_nothing_in_a_run_another_process_holds(tmp_path):
    from fdo.evaluate.experiments import GRIDS, grid_jobs, run_job

    (job,) = grid_jobs(GRIDS["fig5"], tmp_path, 1, 400, TINY, ["letter"], ["fdo"])
    out = tmp_path / "letter" / "fdo" / "seed0"
    (out / "tb").mkdir(parents=True)
    for name in ("config.json", "progress.csv"):  # a live run before its first checkpoint
        (out / name).write_text("live\n")
    with run_lock(out):
        result = run_job(job)
    assert result.status == "failed" and "in use" in result.error
    assert (out / "tb").is_dir(), "the live run's files are left alone"
    assert all((out / n).read_text() == "live\n" for n in ("config.json", "progress.csv"))


class _Summary:
    success = episode_return = steps = optimality = (0.5, 0.1)
    episodes = 2


def test_a_budget_no_multiple_of_the_worlds_resumes_its_final_evaluation(tmp_path):
    """404 steps on 8 worlds run to 408; stopped in the final evaluation, the same command (the
    same budget) resumes and finishes that evaluation."""
    from fdo.agents.run import train
    from tests.agents.test_training import tiny

    calls = []

    def final_breaks_once(trainer, episodes):
        calls.append(trainer.stats.env_steps)
        if trainer.stats.env_steps >= 404 and calls.count(trainer.stats.env_steps) == 1:
            raise KeyboardInterrupt  # Ctrl-C in the final evaluation
        return {family: _Summary() for family in trainer.config.eval_tasks}

    cfg = tiny(total_steps=404, num_envs=8, eval_every=200, checkpoint_every=10_000)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train(cfg, out, progress=False, evaluator=final_breaks_once)
    trainer = train(cfg, out, resume=True, progress=False, evaluator=final_breaks_once)
    assert trainer.stats.env_steps == 408 and calls == [200, 400, 408, 408]
    rows = [r.split(",")[0] for r in (out / "evals.csv").read_text().splitlines()[1:]]
    assert rows == [s for s in ("200", "400", "408") for _ in cfg.eval_tasks]
    with pytest.raises(CheckpointError, match="is less"):  # a budget below the steps taken
        train(tiny(total_steps=400, num_envs=8), out, resume=True, progress=False)


def test_a_log_row_cut_short_is_dropped_on_resume_and_ignored_when_read(tmp_path):
    """What a full disk leaves: the last row of a log cut short (no newline), or a row with too
    few fields. The resume drops it before appending, so no row is glued to it; the curves'
    reader skips a malformed row it meets."""
    import csv

    from fdo.agents.run import EVAL_FIELDS, train
    from fdo.viz.evals import read_evals
    from tests.agents.test_training import tiny

    cfg = tiny(total_steps=400, eval_every=200, checkpoint_every=10_000)
    out = tmp_path / "run"
    train(cfg, out, progress=False, evaluator=_evaluate)
    evals, progress = out / "evals.csv", out / "progress.csv"
    whole_evals, whole_progress = evals.read_text(), progress.read_text()
    evals.write_text(whole_evals + "400,recur")  # cut in its family
    progress.write_text(whole_progress + "400,1.5\n" + "400,2")  # too few fields, then cut
    train(
        tiny(total_steps=800, eval_every=200), out, resume=True, progress=False, evaluator=_evaluate
    )
    for path, whole in ((evals, whole_evals), (progress, whole_progress)):
        text = path.read_text()
        assert text.startswith(whole) and text.endswith("\n")
        rows = list(csv.reader(text.splitlines()))
        assert all(len(r) == len(rows[0]) for r in rows), f"a malformed row kept in {path.name}"
    families = {r["family"] for r in csv.DictReader(evals.open())}
    assert families == set(cfg.eval_tasks)

    glued = tmp_path / "glued.csv"
    glued.write_text(
        ",".join(EVAL_FIELDS)
        + "\n"
        + "200,dnf,2,0.5,0.1,0.5,0.1,3,0.5,0.1\n"
        + "400,recur400,dnf,2,0.5,0.1,0.5,0.1,3,0.5,0.1\n"  # a cut row with the next glued on
        + "400,dnf,2,0.5\n"  # too few fields
        + "600,dnf,2,x,0.1,0.5,0.1,3,0.5,0.1\n"  # not a number
        + "800,dnf,2,0.5,0.1,0.5,0.1,3,0.5,0.1"  # cut after its last field: still whole
    )
    assert sorted(read_evals(glued)) == [("dnf", 200), ("dnf", 800)]


def _evaluate(trainer, episodes):
    return {family: _Summary() for family in trainer.config.eval_tasks}


def _grid(out, steps, **settings) -> list[str]:
    import sys

    cmd = [sys.executable, "-m", "fdo.cli.main", "experiment", "fig8", "--out", str(out)]
    cmd += ["--seeds", "1", "--steps", str(steps), "--workers", "1", "--envs", "nav1-point"]
    cmd += ["--methods", "fdo"]
    for key, value in settings.items():
        cmd += ["--set", f"{key}={value}"]
    return cmd


NAV = dict(  # a PPO update of ~2 s, most of a run's time, as the paper's runs are
    ppo_steps=2048,
    ppo_epochs=8,
    max_level=1,
    eval_tasks="dnf",
    eval_episodes=1,
    eval_every=10_000_000,
    checkpoint_every=10_000_000,
    threads=1,
)


def _rows(path) -> list[int]:
    try:
        lines = path.read_text().splitlines()[1:]
    except FileNotFoundError:
        return []
    return [int(line.split(",")[0]) for line in lines if line.split(",")[0].isdigit()]


def _wait_for(condition, proc, timeout=120.0) -> None:
    import time

    deadline = time.time() + timeout
    while not condition() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    assert condition(), proc.communicate(timeout=60)[1][-3000:]


def _pool_workers(pid: int) -> list[int]:
    from tests.evaluate.test_experiments import _children

    return [k for k in _children(pid) if "spawn" in open(f"/proc/{k}/cmdline").read()]


def _gone(pid: int) -> bool:
    import os

    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    try:
        return open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="needs Linux /proc")
def test_ctrl_c_on_a_grid_during_a_ppo_update_saves_the_run_and_the_rerun_resumes_it(tmp_path):
    """The terminal's SIGINT reaches the grid and its pool workers at once. The run in
    progress finishes its update and saves; the grid waits for it; the same command resumes."""
    import signal
    import subprocess
    import time

    from fdo.agents import load_trainer

    out = tmp_path / "grid"
    run_dir = out / "nav1-point" / "fdo" / "seed0"
    proc = subprocess.Popen(
        _grid(out, 20480, **NAV),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's job
        # SIGINT as a terminal gives it, also when the suite runs under nohup or & (ignored)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        _wait_for(lambda: any(s >= 2048 for s in _rows(run_dir / "progress.csv")), proc)
        workers = _pool_workers(proc.pid)
        assert workers, "the run goes on in a pool worker"
        time.sleep(1.0)  # past the next rollout (~0.5 s), inside the second update
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole group
        _, err = proc.communicate(timeout=120)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert proc.returncode == 130 and "resumes them" in err, err[-3000:]
    assert all(_gone(pid) for pid in workers), "the grid exits after its workers"
    steps = load_trainer(run_dir / "checkpoint.pt").stats.env_steps
    assert steps >= 4096, "saved after the update it was in, not lost"
    logged = _rows(run_dir / "progress.csv")

    rerun = subprocess.run(  # the same grid, its budget cut to the steps saved: it resumes
        _grid(out, steps, **NAV), capture_output=True, text=True, timeout=300
    )
    assert rerun.returncode == 0 and "1 finished" in rerun.stdout, rerun.stderr[-3000:]
    assert json.loads((run_dir / "done.json").read_text())["env_steps"] == steps
    assert _rows(run_dir / "progress.csv")[: len(logged)] == logged


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="needs Linux /proc")
def test_a_grid_killed_outright_leaves_no_worker_behind_and_the_rerun_resumes(tmp_path):
    """``kill -9`` of the grid process: its pool worker notices, saves its run and exits, so
    nothing blocks for ever or holds the run folder when the grid is run again."""
    import signal
    import subprocess
    import sys
    import time

    from fdo.agents import load_trainer

    out = tmp_path / "grid"
    cmd = [sys.executable, "-m", "fdo.cli.main", "experiment", "fig5", "--out", str(out)]
    cmd += ["--seeds", "1", "--workers", "1", "--envs", "letter", "--methods", "fdo"]
    settings = {**TINY, "eval_every": 10_000_000, "checkpoint_every": 10_000_000, "threads": 1}
    for key, value in settings.items():
        cmd += ["--set", f"{key}={value}"]
    run_dir = out / "letter" / "fdo" / "seed0"
    proc = subprocess.Popen(
        cmd + ["--steps", "10000000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        _wait_for(lambda: bool(_rows(run_dir / "progress.csv")), proc)
        workers = _pool_workers(proc.pid)
        assert workers, "the run goes on in a pool worker"
        os.kill(proc.pid, signal.SIGKILL)  # the grid alone
        proc.communicate(timeout=60)
        deadline = time.time() + 60
        while not all(_gone(pid) for pid in workers) and time.time() < deadline:
            time.sleep(0.2)
        assert all(_gone(pid) for pid in workers), "a worker outlived its grid"
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    steps = load_trainer(run_dir / "checkpoint.pt").stats.env_steps
    assert steps > 0, "the orphaned run saved before it exited"
    rerun = subprocess.run(
        cmd + ["--steps", str(steps)], capture_output=True, text=True, timeout=300
    )
    assert rerun.returncode == 0 and "1 finished" in rerun.stdout, rerun.stderr[-3000:]
    assert json.loads((run_dir / "done.json").read_text())["env_steps"] == steps


def test_in_a_grid_worker_any_number_of_signals_in_a_step_still_save_it(tmp_path, monkeypatch):
    """A grid's worker may get the terminal's SIGINT, a scheduler's SIGTERM and its grid's
    SIGTERM in one step: each is one stop, and the run saves after the step."""
    import signal

    from fdo.agents import base, load_trainer, run
    from fdo.agents.options.dqn.trainer import DQNTrainer
    from tests.agents.test_training import tiny

    real_step, seen = DQNTrainer.step, []

    def step(self):
        real_step(self)
        if self.stats.env_steps >= 600 and not seen:  # as if they landed inside an update
            seen.append(self.stats.env_steps)
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGTERM):
                os.kill(os.getpid(), sig)
            real_step(self)
            seen.append(self.stats.env_steps)

    monkeypatch.setattr(DQNTrainer, "step", step)
    monkeypatch.setattr(base, "SECOND_SIGNAL_INTERRUPTS", False)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run.train(tiny(total_steps=5000, checkpoint_every=100_000), out, progress=False)
    assert load_trainer(out / "checkpoint.pt").stats.env_steps == seen[-1]


def test_a_stopped_worker_starts_no_further_run(tmp_path, monkeypatch):
    from fdo.evaluate import experiments, pool

    (job,) = experiments.grid_jobs(
        experiments.GRIDS["fig5"], tmp_path, 1, 400, TINY, ["letter"], ["fdo"]
    )
    monkeypatch.setattr(pool._worker, "stopping", True)
    assert pool.run_job(job).status == "stopped"
    assert not (tmp_path / "letter").exists(), "nothing written for a run not started"


def test_resuming_a_run_with_another_learners_config_names_the_worlds(tmp_path):
    """A grid run's checkpoint resumed with a Navigation config (and the reverse) is refused
    naming both worlds and learners, not a KeyError on the section only one of them has."""
    from fdo.agents import load_trainer, preset
    from fdo.agents.checkpoint import save_trainer
    from fdo.agents.run import make_trainer

    grid = preset("letter", **TINY, total_steps=400)
    nav = preset("nav1-point", num_envs=2, ppo_steps=64, ppo_minibatch=64, total_steps=128)
    for saved, other in ((grid, nav), (nav, grid)):
        path = tmp_path / f"{saved.env}.pt"
        save_trainer(make_trainer(saved), path)
        with pytest.raises(CheckpointError, match="worlds of different learners"):
            load_trainer(path, other)
