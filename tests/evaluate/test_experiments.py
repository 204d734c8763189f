"""Experiment grids: definitions, the local and Ray backends, skip/resume, and fdo plot."""

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from typer.testing import CliRunner

from fdo.agents import TrainConfig, load_trainer
from fdo.agents.checkpoint import save_trainer
from fdo.agents.run import EVAL_FIELDS, make_trainer
from fdo.cli.main import app
from fdo.evaluate.experiments import FIG9_TASKS, GRIDS, Job, grid_jobs, run_grid, run_job
from fdo.evaluate.records import t975
from fdo.viz.curves import _families, curve, plot_grid
from fdo.viz.evals import load_grid

runner = CliRunner()

TINY = dict(
    num_envs=8,
    learning_starts=200,
    buffer_size=3000,
    batch_size=32,
    v_batch_size=16,
    q_update_every=16,
    v_update_every=16,
    gcn_steps=1,
    n_candidates=2,
    max_level=2,
    eval_every=200,
    eval_episodes=2,
)


def test_grids_are_the_papers_figures(tmp_path):
    fig5 = grid_jobs(GRIDS["fig5"], tmp_path, seeds=2, steps=1000)
    assert len(fig5) == 2 * 5 * 2
    assert {(j.env, j.config["method"]) for j in fig5} == {
        (env, m) for env in ("letter", "room-ego") for m in ("fdo", "option", "gcn-ltl", "gru-ltl")
    }
    floors = {j.variant: j.config["dqn"]["v_q_floor"] for j in fig5}
    assert floors == {
        "fdo": False,
        "fdo-vfloor": True,
        "option": False,
        "gcn-ltl": False,
        "gru-ltl": False,
    }, "the V floor only where asked, the paper's FDO without it"
    room = next(j for j in fig5 if j.env == "room-ego" and j.variant == "gcn-ltl" and j.seed == 1)
    assert room.out == str(tmp_path / "room-ego" / "gcn-ltl" / "seed1")
    assert room.config["seed"] == 1 and room.config["total_steps"] == 1000
    assert room.config["lr"] == 2e-4, "the world's preset (Table 2) applies to baselines too"
    assert [j.seed for j in fig5] == [0] * 10 + [1] * 10, "seed-major: a cut grid compares fully"
    fig7 = {j.variant: j.config for j in grid_jobs(GRIDS["fig7"], tmp_path, 1, envs=["letter"])}
    assert fig7["no-her"]["use_her"] is False and fig7["no-value"]["use_value"] is False
    assert fig7["gru"]["encoder"] == "gru" and fig7["fdo"]["method"] == "fdo"
    assert fig7["fdo"]["total_steps"] == 2_000_000, "no --steps: the preset's budget"
    fig9 = grid_jobs(GRIDS["fig9"], tmp_path, seeds=1)
    assert sorted({(j.config["env"], j.variant) for j in fig9}) == [
        (env, m)
        for env in ("letter10", "letter15", "letter20")
        for m in ("fdo", "fdo-vfloor", "gcn-ltl")
    ]
    assert FIG9_TASKS == ("long:4", "long:6", "long:8")
    for job in fig9:  # A.6's tasks, also through JSON (how a job's config is saved)
        assert TrainConfig.from_dict(json.loads(json.dumps(job.config))).eval_tasks == FIG9_TASKS
    others = [j.config for j in fig5] + list(fig7.values())
    assert all(c["eval_tasks"] == ("dnf", "recursive") for c in others)
    mine = grid_jobs(GRIDS["fig9"], tmp_path, 1, overrides={"eval_tasks": "long:2"})
    assert {j.config["eval_tasks"] for j in mine} == {("long:2",)}, "--set wins over the grid"
    with pytest.raises(ValueError, match="no world mars"):
        grid_jobs(GRIDS["fig5"], tmp_path, envs=["mars"])
    with pytest.raises(ValueError, match="unknown experiment"):
        run_grid("fig99", tmp_path)


def test_two_run_grid_runs_in_the_local_pool_then_skips_and_plots(tmp_path):
    out = tmp_path / "grid"
    args = ["experiment", "fig5", "--out", str(out), "--seeds", "2", "--steps", "400"]
    args += ["--workers", "2", "--envs", "letter", "--methods", "gcn-ltl"]
    for key, value in TINY.items():
        args += ["--set", f"{key}={value}"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert res.output.count("  finished ") == 2 and "2 runs: 2 finished" in res.output
    for seed in (0, 1):
        run = out / "letter" / "gcn-ltl" / f"seed{seed}"
        assert json.loads((run / "done.json").read_text())["env_steps"] >= 400
        assert json.loads((run / "config.json").read_text())["seed"] == seed
        assert (run / "agent.pt").exists()
    res = runner.invoke(app, args)
    assert res.exit_code == 0 and "2 runs: 0 finished, 2 skipped" in res.output, res.output

    res = runner.invoke(app, ["plot", str(out)])
    assert res.exit_code == 0, res.output
    for metric in ("success", "return", "optimality"):
        for ext in ("png", "svg"):
            assert (out / f"{metric}.{ext}").stat().st_size > 1000
    table = (out / "results.md").read_text()
    assert "| letter | DNF | gcn-ltl | 2 | 400 |" in table
    assert "| letter | Rec. | gcn-ltl | 2 | 400 |" in table and "±" in table


def _job(tmp_path, **config) -> Job:
    jobs = grid_jobs(GRIDS["fig5"], tmp_path, 1, 400, {**TINY, **config}, ["letter"], ["fdo"])
    return jobs[0]


def test_an_interrupted_run_resumes_from_its_checkpoint(tmp_path):
    from fdo.agents import TrainConfig

    job = _job(tmp_path)
    out = tmp_path / "letter" / "fdo" / "seed0"
    out.mkdir(parents=True)
    trainer = make_trainer(TrainConfig.from_dict(job.config))
    while trainer.stats.env_steps < 200:
        trainer.step()
    trainer.stats.relabelled += 1000  # a mark only the saved trainer carries
    save_trainer(trainer, out / "checkpoint.pt")
    (out / "progress.csv").write_text("env_steps\n200\n")
    result = run_job(job)
    assert result.status == "finished", result.error
    resumed = load_trainer(out / "checkpoint.pt")
    assert resumed.stats.env_steps >= 400 and resumed.stats.relabelled >= 1000
    assert (out / "progress.csv").read_text().startswith("env_steps\n200\n")


def test_a_run_that_died_before_its_first_checkpoint_starts_over(tmp_path):
    job = _job(tmp_path)
    out = tmp_path / "letter" / "fdo" / "seed0"
    out.mkdir(parents=True)
    (out / "evals.csv").write_text(",".join(EVAL_FIELDS) + "\n" + ",".join(["7"] * 10) + "\n")
    assert run_job(job).status == "finished"
    steps = [row["env_steps"] for row in csv.DictReader((out / "evals.csv").open())]
    assert steps == ["200", "200", "400", "400"], "the stale row is gone, nothing appended twice"


def test_failures_are_reported_per_run(tmp_path):
    job = _job(tmp_path, env="nowhere")
    result = run_job(job)
    assert result.status == "failed" and "unknown environment" in result.error
    assert not (tmp_path / "letter" / "fdo" / "seed0" / "done.json").exists()


def test_ray_backend_without_ray_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` fail
    with pytest.raises(RuntimeError, match=r"fdo\[ray\]"):
        run_grid("fig5", tmp_path, seeds=1, backend="ray")
    res = runner.invoke(app, ["experiment", "fig5", "--out", str(tmp_path), "--backend", "ray"])
    assert res.exit_code == 2 and "fdo[ray]" in res.output


def test_two_run_grid_runs_on_a_local_ray_instance_then_skips_and_plots(tmp_path, monkeypatch):
    ray = pytest.importorskip("ray")
    monkeypatch.chdir(tmp_path)  # a relative --out: the runs are written where the driver means
    args = ["experiment", "fig5", "--out", "grid", "--seeds", "2", "--steps", "400"]
    args += ["--backend", "ray", "--workers", "2", "--envs", "letter", "--methods", "gru-ltl"]
    for key, value in TINY.items():
        args += ["--set", f"{key}={value}"]
    try:  # the command starts a local Ray instance of 2 CPUs and stops it
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
        assert not ray.is_initialized(), "the instance it started is shut down"
        assert res.output.count("  finished ") == 2 and "2 runs: 2 finished" in res.output
        out = tmp_path / "grid"
        for seed in (0, 1):
            run = out / "letter" / "gru-ltl" / f"seed{seed}"
            assert json.loads((run / "done.json").read_text())["env_steps"] >= 400
            config = json.loads((run / "config.json").read_text())
            assert config["seed"] == seed and config["threads"] == 1, "one torch thread per task"
            assert (run / "evals.csv").exists() and (run / "progress.csv").exists()
            assert (run / "agent.pt").exists()
        res = runner.invoke(app, args)
        assert res.exit_code == 0 and "2 runs: 0 finished, 2 skipped" in res.output, res.output
    finally:
        if ray.is_initialized():
            ray.shutdown()

    res = runner.invoke(app, ["plot", "grid"])
    assert res.exit_code == 0, res.output
    for metric in ("success", "return", "optimality"):
        for ext in ("png", "svg"):
            assert (out / f"{metric}.{ext}").stat().st_size > 1000
    table = (out / "results.md").read_text()
    assert "| letter | DNF | gru-ltl | 2 | 400 |" in table


def _write_evals(path, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=EVAL_FIELDS, restval=0)
        w.writeheader()
        for steps, family, success in rows:
            w.writerow(dict(env_steps=steps, family=family, success=success, optimality=success))


def test_curves_average_over_seeds_and_the_table_has_t_intervals(tmp_path):
    base = tmp_path / "letter" / "fdo"
    _write_evals(base / "seed0" / "evals.csv", [(100, "dnf", 0.2), (200, "dnf", 0.4)])
    # seed 1 was resumed: step 200 evaluated twice, the later row counts
    _write_evals(
        base / "seed1" / "evals.csv", [(100, "dnf", 0.4), (200, "dnf", 0.0), (200, "dnf", 0.8)]
    )
    _write_evals(tmp_path / "letter" / "option" / "seed0" / "evals.csv", [(200, "dnf", 0.5)])
    runs = load_grid(tmp_path)
    c = curve(runs[("letter", "fdo")], "dnf", "success")
    assert c.steps.tolist() == [100, 200] and c.seeds.tolist() == [2, 2]
    np.testing.assert_allclose(c.mean, [0.3, 0.6])
    np.testing.assert_allclose(c.se, [0.1, 0.2])  # sd / sqrt(2)
    written = plot_grid(tmp_path, tmp_path / "plots")
    assert {p.name for p in written} >= {"success.png", "return.svg", "results.md"}
    table = (tmp_path / "plots" / "results.md").read_text()
    half = t975(1) * 0.2  # t_{0.975, 1} * se
    assert f"| letter | DNF | fdo | 2 | 200 | 0.600 ± {half:.3f} |" in table
    assert "| letter | DNF | option | 1 | 200 | 0.500 |" in table
    assert t975(4) == pytest.approx(2.776) and t975(1000) == pytest.approx(1.962, abs=1e-3)


def test_plot_draws_a_panel_per_family_found(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for world in ("letter10", "letter20"):
        for variant in ("fdo", "gcn-ltl"):
            rows = [(100, f, 0.5) for f in ("long:8", "long:10", "long:4", "dnf")]
            _write_evals(tmp_path / world / variant / "seed0" / "evals.csv", rows)
    _write_evals(tmp_path / "letter20" / "fdo-vfloor" / "seed0" / "evals.csv", [(100, "dnf", 0.7)])
    runs = load_grid(tmp_path)
    assert _families(runs) == ["dnf", "long:4", "long:8", "long:10"]
    legends = []
    real_legend = Figure.legend

    def legend(fig, handles, labels, **kw):
        legends.append(list(labels))
        return real_legend(fig, handles, labels, **kw)

    monkeypatch.setattr(Figure, "legend", legend)
    written = plot_grid(tmp_path)
    assert (tmp_path / "success.png").stat().st_size > 1000 and len(written) == 7
    assert legends == [["fdo", "fdo-vfloor", "gcn-ltl"]] * 3, "a variant of one world only is named"
    table = (tmp_path / "results.md").read_text()
    assert "| letter20 | long d=10 | gcn-ltl | 1 | 100 | 0.500 |" in table
    assert table.index("long d=4") < table.index("long d=8") < table.index("long d=10")
    res = runner.invoke(app, ["plot", str(tmp_path), "--envs", "letter20", "--out", "only20"])
    assert res.exit_code == 0, res.output
    assert "| letter20 |" in Path("only20", "results.md").read_text()
    assert "| letter10 |" not in Path("only20", "results.md").read_text(), "--envs drops a world"
    res = runner.invoke(app, ["plot", str(tmp_path), "--envs", "mars"])
    assert res.exit_code == 2 and "no world mars" in res.output


def test_plot_at_compares_runs_of_different_lengths_at_one_budget(tmp_path):
    _write_evals(
        tmp_path / "letter" / "fdo" / "seed0" / "evals.csv", [(100, "dnf", 0.2), (300, "dnf", 0.9)]
    )
    _write_evals(
        tmp_path / "letter" / "gcn-ltl" / "seed0" / "evals.csv",
        [(100, "dnf", 0.1), (200, "dnf", 0.3)],
    )
    res = runner.invoke(app, ["plot", str(tmp_path), "--at", "250", "--out", str(tmp_path / "p")])
    assert res.exit_code == 0, res.output
    table = (tmp_path / "p" / "results.md").read_text()
    assert "at or before 250 env steps" in table
    assert "| letter | DNF | fdo | 1 | 100 | 0.200 |" in table  # not its 300-step row
    assert "| letter | DNF | gcn-ltl | 1 | 200 | 0.300 |" in table
    res = runner.invoke(app, ["plot", str(tmp_path), "--at", "50"])
    assert res.exit_code == 2 and "at or before 50 steps" in res.output


def test_plot_of_an_empty_folder_fails_clearly(tmp_path):
    res = runner.invoke(app, ["plot", str(tmp_path)])
    assert res.exit_code == 2 and "evals.csv" in res.output


def test_seeds_are_a_count_a_range_or_a_list(tmp_path):
    from fdo.cli.experiment_cmd import _seeds

    assert _seeds("3") == 3 and _seeds("3-4") == [3, 4] and _seeds("1,3") == [1, 3]
    jobs = grid_jobs(GRIDS["fig7"], tmp_path, [2, 1], envs=["letter"], variants=["gru"])
    assert [j.seed for j in jobs] == [1, 2], "the seeds given, in order, not 0 .. N-1"
    assert jobs[1].out == str(tmp_path / "letter" / "gru" / "seed2")
    assert jobs[1].config["seed"] == 2
    with pytest.raises(ValueError, match="seeds"):
        grid_jobs(GRIDS["fig7"], tmp_path, [], envs=["letter"])
    for bad in ("0", "4-2", "x", "-1", "1,,-2"):
        res = runner.invoke(app, ["experiment", "fig7", "--out", str(tmp_path), "--seeds", bad])
        assert res.exit_code == 2 and "--seeds takes" in res.output, (bad, res.output)
    assert not list(tmp_path.iterdir()), "a bad --seeds starts nothing"


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc)."""
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            kids.append(int(stat.parent.name))
    return kids


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_a_stopped_grid_stops_its_runs(tmp_path):
    """SIGTERM to `fdo experiment` (kill, a scheduler's limit) must not leave its runs going on
    as orphans that write into folders a restarted grid resumes."""
    import os
    import signal
    import subprocess

    out = tmp_path / "grid"
    cmd = [sys.executable, "-m", "fdo.cli.main", "experiment", "fig5", "--out", str(out)]
    cmd += ["--seeds", "1", "--steps", "10000000", "--workers", "1", "--envs", "letter"]
    cmd += ["--methods", "fdo"]
    for key, value in {**TINY, "eval_every": 10_000_000, "threads": 1}.items():
        cmd += ["--set", f"{key}={value}"]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        _stop_and_check(proc, out / "letter" / "fdo" / "seed0" / "progress.csv")
    finally:  # never leave the grid or its worker behind, whatever failed
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def _stop_and_check(proc, progress: Path) -> None:
    import os
    import signal
    import time

    deadline = time.time() + 120
    while not progress.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert progress.exists(), proc.communicate()[1]
    workers = [k for k in _children(proc.pid) if "spawn" in Path(f"/proc/{k}/cmdline").read_text()]
    assert workers, "the run goes on in a pool worker"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "resumes them" in err
    time.sleep(0.5)
    for pid in workers:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            continue
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        assert state == "Z", f"worker {pid} still running after the grid stopped"


def test_the_navigation_grids_run_ppo_options(tmp_path):
    fig8 = grid_jobs(GRIDS["fig8"], tmp_path, 1)
    assert sorted((j.config["env"], j.variant) for j in fig8) == [
        ("nav1-point", "fdo"),
        ("nav1-point", "no-value"),
        ("nav2-point", "fdo"),
        ("nav2-point", "no-value"),
    ]
    assert all(j.config["total_steps"] == 15_000_000 for j in fig8), "Table 1's budget"
    fig11 = {j.variant: j.config for j in grid_jobs(GRIDS["fig11"], tmp_path, 1)}
    assert fig11["option"]["method"] == "option" and fig11["no-value"]["use_value"] is False
    assert {c["env"] for c in fig11.values()} == {"nav1-car"}
    (job,) = grid_jobs(
        GRIDS["fig8"],
        tmp_path,
        1,
        2048,
        {"eval_every": 2048, "eval_episodes": 1, "eval_tasks": ("dnf",), "max_level": 1},
        ["nav1-point"],
        ["no-value"],
    )
    result = run_job(job)
    assert result.status == "finished", result.error
    rows = (Path(job.out) / "evals.csv").read_text().splitlines()
    assert rows[0].startswith("env_steps,family") and rows[1].startswith("2048,dnf,1,")
