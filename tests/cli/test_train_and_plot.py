"""What ``fdo train`` tells at its end (the final zero-shot scores, the logs, the plot command)
and ``fdo plot`` on the folders it writes: one run, several, an experiment grid."""

import csv
import json

import pytest

from tests.cli.helpers import invoke, refused

TINY = [
    "--env", "letter", "--total-steps", "400", "--eval-every", "200", "--eval-episodes", "2",
    "--num-envs", "4", "--learning-starts", "100", "--buffer-size", "1000", "--batch-size", "16",
    "--v-batch-size", "8", "--gcn-steps", "1", "--threads", "1", "--quiet",
]  # fmt: skip


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A finished tiny ``fdo train`` run: (its folder, what the command printed)."""
    run = tmp_path_factory.mktemp("train") / "letter-fdo"
    res = invoke("train", *TINY, "--out", run)
    assert res.exit_code == 0, res.output
    return run, res.output


def test_train_ends_with_the_final_scores_the_logs_and_the_plot_command(trained):
    run, output = trained
    with (run / "evals.csv").open() as fh:
        last = [row for row in csv.DictReader(fh) if row["env_steps"] == "400"]
    assert [row["family"] for row in last] == ["dnf", "recursive"]
    lines = output.splitlines()
    at = lines.index(f"done: {run / 'agent.pt'}")
    assert lines[at + 1] == (
        "final zero-shot scores at 400 env steps (2 episodes per family, evaluation seed 12345; "
        "± 95% CI):"
    )
    for line, row in zip(lines[at + 2 : at + 4], last):
        success = f"success {float(row['success']):.2f} ± {float(row['success_ci']):.2f}"
        ratio = f"optimality {float(row['optimality']):.2f} ± {float(row['optimality_ci']):.2f}"
        assert line.split() == [row["family"], *success.split(), *ratio.split()], line
    assert lines[at + 4] == f"training logs: tensorboard --logdir {run / 'tb'}"
    assert (run / "tb").is_dir() and any((run / "tb").iterdir())
    assert lines[at + 5] == f"learning curves: fdo plot {run}"


def test_the_summary_names_the_ratio_of_a_navigation_world(tmp_path):
    from fdo.agents import TrainConfig
    from fdo.cli.train_cmd import run_summary

    _evals(tmp_path, [(1000, "dnf", 0.5, 0.25)])
    config = TrainConfig(env="nav1-point", eval_episodes=8, eval_seed=7)
    lines = run_summary(tmp_path, config)
    assert "(8 episodes per family, evaluation seed 7;" in lines[0]
    assert lines[1].split() == ["dnf", "success", "0.50", "bound", "/", "steps", "0.25"]
    assert "optimality" not in "\n".join(lines), "Navigation has no exact optimum"
    assert lines[-1] == f"learning curves: fdo plot {tmp_path}"
    assert not any("tensorboard" in line for line in lines), "no tb folder, no line"


def _evals(folder, rows, config=None):
    """An evals.csv of (env_steps, family, success, optimality) rows, and a config.json."""
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / "evals.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["env_steps", "family", "episodes", "success", "return", "optimality"])
        for steps, family, success, optimality in rows:
            w.writerow([steps, family, 8, success, 0.0, optimality])
    if config is not None:
        (folder / "config.json").write_text(json.dumps(config))


@pytest.fixture
def drawn(monkeypatch):
    """The figures ``fdo plot`` saves, as {file name: figure}, and the legends it draws."""
    from matplotlib.figure import Figure

    from fdo.viz import curves

    figures, legends, saved = {}, [], []
    real_save, real_legend, real_write = Figure.savefig, Figure.legend, curves._write_whole

    def savefig(fig, fh, **kw):
        saved.append(fig)
        return real_save(fig, fh, **kw)

    def write_whole(path, write):
        real_write(path, write)
        if path.suffix in (".png", ".svg"):
            figures[path.name] = saved[-1]

    def legend(fig, handles, labels, **kw):
        legends.append(list(labels))
        return real_legend(fig, handles, labels, **kw)

    monkeypatch.setattr(Figure, "savefig", savefig)
    monkeypatch.setattr(Figure, "legend", legend)
    monkeypatch.setattr(curves, "_write_whole", write_whole)
    return figures, legends


def test_plot_takes_the_folder_train_writes(trained, drawn):
    run, _ = trained
    res = invoke("plot", run)
    assert res.exit_code == 0, res.output
    assert (run / "success.png").stat().st_size > 1000
    assert "| letter | DNF | fdo | 1 | 400 |" in (run / "results.md").read_text()
    assert drawn[1] == [["fdo"]] * 3


def test_plot_draws_several_runs_and_grids_a_curve_each(tmp_path, monkeypatch, drawn):
    monkeypatch.chdir(tmp_path)
    base = dict(env="letter", eval_episodes=8, eval_seed=12345)
    _evals(
        tmp_path / "a", [(100, "dnf", 0.2, 0.1), (200, "dnf", 0.4, 0.3)], {**base, "method": "fdo"}
    )
    _evals(tmp_path / "b", [(100, "dnf", 0.6, 0.5)], {**base, "method": "gcn-ltl"})
    res = invoke("plot", tmp_path / "a", tmp_path / "b")
    assert res.exit_code == 0, res.output
    assert drawn[1][-1] == ["fdo", "gcn-ltl"], "labelled by method"
    table = (tmp_path / "plots" / "results.md").read_text()  # several folders: ./plots
    assert "| letter | DNF | fdo | 1 | 200 | 0.400 |" in table
    assert "| letter | DNF | gcn-ltl | 1 | 100 | 0.600 |" in table
    # two runs of one method: the folder names tell them apart; a grid's variants beside them
    _evals(tmp_path / "c", [(100, "dnf", 0.9, 0.8)], {**base, "method": "fdo", "seed": 1})
    _evals(tmp_path / "grid" / "letter" / "option" / "seed0", [(100, "dnf", 0.1, 0.1)])
    res = invoke("plot", "a", "c", "grid", "--out", "mixed")
    assert res.exit_code == 0, res.output
    assert drawn[1][-1] == ["fdo (a)", "fdo (c)", "option"]
    table = (tmp_path / "mixed" / "results.md").read_text()
    assert "| letter | DNF | fdo (c) | 1 | 100 | 0.900 |" in table
    assert "| letter | DNF | option | 1 | 100 | 0.100 |" in table
    (tmp_path / "empty").mkdir()
    refused(invoke("plot", "a", "empty"), "empty holds neither an evals.csv")
    refused(invoke("plot", "a", "nowhere"), "nowhere: no such folder")


def test_a_navigation_plot_says_bound_over_steps_and_gives_its_episodes_and_seed(tmp_path, drawn):
    config = dict(env="nav1-point", method="fdo", eval_episodes=8, eval_seed=7)
    _evals(tmp_path / "nav", [(1000, "dnf", 0.5, 0.25), (2000, "dnf", 0.6, 0.3)], config)
    _evals(tmp_path / "grid" / "letter" / "fdo" / "seed0", [(100, "dnf", 0.55, 0.4)])
    res = invoke("plot", tmp_path / "nav", tmp_path / "grid", "--out", tmp_path / "out")
    assert res.exit_code == 0, res.output
    figures = drawn[0]
    ratio = figures["optimality.png"].axes
    by_world = {ax.get_title().split(":")[0]: ax.get_ylabel() for ax in ratio}
    assert by_world == {"nav1-point": "bound / steps", "letter": "optimality"}
    for ax in figures["success.png"].axes:
        assert ax.get_ylim() == (0.0, 1.0), "success on one fixed scale"
    caption = figures["success.png"].get_suptitle()
    assert "8 episodes per task family, evaluation seed 7" in caption
    table = (tmp_path / "out" / "results.md").read_text()
    assert "bound / steps" in table and "evaluation seed 7" in table
    res = invoke("plot", tmp_path / "nav")
    assert res.exit_code == 0, res.output
    assert [ax.get_ylabel() for ax in drawn[0]["optimality.png"].axes] == ["bound / steps"]
    assert (
        "| world | tasks | method | seeds | final steps | success | return | bound / steps |"
        in (tmp_path / "nav" / "results.md").read_text()
    )


def test_plot_skips_malformed_rows_and_values_that_are_not_finite(tmp_path):
    run = tmp_path / "run"
    _evals(run, [(100, "dnf", 0.2, 0.1), (200, "dnf", 0.4, 0.3), (300, "dnf", "nan", "inf")])
    with (run / "evals.csv").open("a") as fh:
        fh.write("400,dnf,8,0.9\n")  # a row cut short: the run was stopped while writing it
        fh.write("oops,dnf,8,0.9,0,0.9\n")
    res = invoke("plot", run)
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output
    assert f"warning: {run / 'evals.csv'}: skipped 2 malformed row(s) (lines 5, 6)" in res.output
    assert "not finite (NaN, inf) in 1 row(s) (line 4)" in res.output
    table = (run / "results.md").read_text()
    assert "nan" not in table and "inf" not in table
    # the last finite success and ratio (at 200 steps), the return of the 300-step row
    assert "| unknown world | DNF | run | 1 | 300 | 0.400 | 0.000 | 0.300 |" in table


def test_plot_of_an_evals_file_without_the_columns_names_the_file_and_columns(tmp_path):
    (tmp_path / "run").mkdir()
    path = tmp_path / "run" / "evals.csv"
    path.write_text("env_steps,family,score\n100,dnf,0.5\n")
    refused(invoke("plot", tmp_path / "run"), str(path), "success, return, optimality")
    path.write_text("")
    refused(invoke("plot", tmp_path / "run"), str(path), "it is empty")
    path.write_bytes(b"\xff\xfe\x00garbage")
    refused(invoke("plot", tmp_path / "run"), f"cannot read {path}")


def test_plot_on_a_full_disk_names_the_file_and_leaves_no_partial_one(tmp_path, monkeypatch):
    import errno
    import os
    from pathlib import Path

    from matplotlib.figure import Figure

    run = tmp_path / "run"
    _evals(run, [(100, "dnf", 0.2, 0.1)])
    real_save = Figure.savefig

    def full_on_svg(fig, fh, format=None, **kw):
        if format == "svg":
            fh.write(b"<svg half")
            fh.flush()
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_save(fig, fh, format=format, **kw)

    monkeypatch.setattr(Figure, "savefig", full_on_svg)
    res = invoke("plot", run, "--out", tmp_path / "out")
    refused(res, f"cannot write {tmp_path / 'out' / 'success.svg'}", "no space left")
    assert os.listdir(tmp_path / "out") == ["success.png"], "no partial svg, no temporary file"
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "success.svg").write_text("the last plot")
    refused(invoke("plot", run, "--out", tmp_path / "old"), "success.svg", "no space left")
    assert (tmp_path / "old" / "success.svg").read_text() == "the last plot", "the old one kept"
    if Path("/dev/full").exists():
        refused(invoke("plot", run, "--out", "/dev/full"), "cannot write /dev/full")
