"""The figure procedures behind ``fdo experiment`` and ``fdo eval``: learning curves from a run's
snapshots, a grid's final agents paired against a reference, a pair of evaluations, and a
results table that reads back the files it already wrote."""

import json
import shutil
from pathlib import Path

from fdo.evaluate.tables import table_tasks
from tests.cli.helpers import LETTER, invoke, refused


def _kept_run(folder: Path, steps=(1000, 2000)) -> Path:
    """A run folder as ``fdo train --snapshot-every 1000`` keeps it (the shipped agent as every
    snapshot, a progress.csv of its wall-clock, resumed once)."""
    (folder / "snapshots").mkdir(parents=True)
    for n in steps:
        shutil.copy(LETTER, folder / "snapshots" / f"agent-{n}.pt")
    # resumed at 1000 steps: the clock starts again there
    (folder / "progress.csv").write_text("env_steps,seconds\n0,0\n1000,60\n1500,20\n2000,80\n")
    return folder


def test_a_curve_evaluates_every_snapshot_and_joins_earlier_rows(tmp_path):
    run = _kept_run(tmp_path / "run")
    out = tmp_path / "curve"
    res = invoke("experiment", "curve", "--runs", f"fdo={run}", "--tasks", "dnf,recursive",
                 "--episodes", 3, "--out", out)  # fmt: skip
    assert res.exit_code == 0, res.output
    lines = (out / "curve.csv").read_text().splitlines()
    assert lines[0].startswith("run,env_steps,seconds,dnf,dnf-steps,recursive")
    assert [line.split(",")[:3] for line in lines[1:]] == [
        ["fdo", "1000", "60.0"],
        ["fdo", "2000", "140.0"],
    ]
    assert lines[1].split(",")[3:] == lines[2].split(",")[3:]  # one agent, the same episodes
    assert (out / "curve.png").stat().st_size > 10_000 and (out / "curve.svg").is_file()
    again = tmp_path / "again"
    res = invoke("experiment", "curve", "--csv", out / "curve.csv", "--tasks", "dnf,recursive",
                 "--out", again)  # fmt: skip
    assert res.exit_code == 0, res.output
    assert (again / "curve.csv").read_text().count("\nfdo,") == 2  # drawn, nothing evaluated


def test_a_curve_refuses_a_run_without_snapshots_before_any_episode(tmp_path):
    (tmp_path / "run").mkdir()
    res = invoke("experiment", "curve", "--runs", f"fdo={tmp_path / 'run'}", "--out", tmp_path)
    refused(res, "no snapshots/agent-<N>.pt", "--snapshot-every")
    refused(invoke("experiment", "curve", "--runs", "fdo", "--out", tmp_path), "give LABEL=RUN")
    refused(invoke("experiment", "curve", "--out", tmp_path), "nothing to draw")


def test_final_pairs_every_method_against_the_reference_on_the_same_episodes(tmp_path):
    for method in ("fdo", "option"):
        for seed in (0, 1):
            run = tmp_path / "grid" / "letter" / method / f"seed{seed}"
            run.mkdir(parents=True)
            shutil.copy(LETTER, run / "agent.pt")
    args = ("experiment", "final", "--out", tmp_path / "grid", "--tasks", "dnf",
            "--episodes", 4, "--seeds", "1001-1002")  # fmt: skip
    res = invoke(*args)
    assert res.exit_code == 0, res.output
    table = (tmp_path / "grid" / "final.md").read_text()
    rows = [line for line in table.splitlines() if line.startswith("| letter |")]
    assert [r.split(" | ")[2] for r in rows] == ["fdo", "option"]
    assert rows[1].endswith("| +0.000 ± 0.000 | +0.000 ± 0.000 |")  # the same agent twice
    assert rows[0].split(" | ")[3:5] == ["2", "8"]  # training seeds, episodes per run
    assert len(list((tmp_path / "grid").rglob("final/dnf-100*.json"))) == 8
    again = invoke(*args)
    assert again.exit_code == 0 and again.output.count("(read from its file)") == 8


def test_paired_compares_two_evaluations_and_refuses_other_episodes(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for path, seed in ((a, 1), (b, 2)):
        res = invoke(
            "eval", "--checkpoint", LETTER, "--episodes", 3, "--seed", seed, "--json", path
        )
        assert res.exit_code == 0, res.output
    same = invoke("experiment", "paired", "--pairs", f"{a}:{a}")
    assert same.exit_code == 0 and "success +0.000 ± 0.000" in same.output
    refused(invoke("experiment", "paired", "--pairs", f"{a}:{b}"), "not the same episodes")
    refused(invoke("experiment", "paired", "--pairs", str(a)), "A.json:B.json")


def test_a_table_reads_back_its_own_files_and_runs_other_settings_again(tmp_path):
    args = ["eval", "--checkpoint", LETTER, "--tasks", "dnf,recursive", "--seeds", "1-2",
            "--out", tmp_path]  # fmt: skip
    first = invoke(*args, "--episodes", 2)
    assert first.exit_code == 0, first.output
    assert sorted(p.name for p in tmp_path.glob("*.json")) == [
        "dnf-1.json", "dnf-2.json", "recursive-1.json", "recursive-2.json"
    ]  # fmt: skip
    summary = (tmp_path / "summary.md").read_text()
    assert "| per seed | outcomes |" in summary
    for row in [r for r in summary.splitlines() if r.startswith("| `")]:
        outcomes = row.split(" | ")[6].strip(" |").split(" / ")  # successes / falsified / time-outs
        assert sum(map(int, outcomes)) == 4, row  # 2 seeds x 2 episodes
    second = invoke(*args, "--episodes", 2)
    assert second.output.count("(read from its file)") == 4
    third = invoke(*args, "--episodes", 3)  # other settings: evaluated again, files replaced
    assert "(read from its file)" not in third.output
    episodes = json.loads((tmp_path / "dnf-1.json").read_text())["episodes"]
    assert len(episodes) == 3


def test_a_table_names_its_rows_by_set_family_or_formula():
    assert list(table_tasks("deepltl-letter")) == [f"deepltl-letter-{k}" for k in range(1, 6)]
    assert table_tasks("dnf,long:6") == {"dnf": "dnf", "long-6": "long:6"}
    assert table_tasks("a ; b") == {"task": "a ; b"}
    assert table_tasks("ltl:F (a, b)") == {"task": "ltl:F (a, b)"}  # a comma in a formula


def test_a_table_runs_again_for_another_agent_at_the_same_path(tmp_path):
    import torch

    agent = tmp_path / "agent.pt"
    shutil.copy(LETTER, agent)
    args = ["eval", "--checkpoint", agent, "--tasks", "dnf", "--episodes", 2, "--seeds", "1-2",
            "--out", tmp_path / "table"]  # fmt: skip
    assert invoke(*args).exit_code == 0
    data = torch.load(agent, weights_only=True)
    data["kappa"] = 0.5  # another agent, written where the first was
    torch.save(data, agent)
    again = invoke(*args)
    assert again.exit_code == 0 and "(read from its file)" not in again.output
    settings = json.loads((tmp_path / "table" / "dnf-1.json").read_text())["settings"]
    assert len(settings["checkpoint_sha256"]) == 64


def test_plot_reads_a_folder_of_kept_evaluations(tmp_path):
    kept = Path(__file__).resolve().parents[2] / "docs" / "results" / "nav-rings"
    for name in ("nav1-point-evals.csv", "nav1-point-config.json", "pointltl2-evals.csv"):
        shutil.copy(kept / name, tmp_path / name)
    res = invoke("plot", tmp_path, "--out", tmp_path / "plots")
    assert res.exit_code == 0, res.output
    table = (tmp_path / "plots" / "results.md").read_text()
    assert "| nav1-point | DNF | fdo | 1 |" in table and "| pointltl2 | DNF | fdo | 1 |" in table
    assert (tmp_path / "plots" / "success.png").is_file()
    refused(invoke("plot", tmp_path / "plots"), "<world>-evals.csv")


def test_a_damaged_file_in_a_table_is_named_not_overwritten(tmp_path):
    (tmp_path / "dnf-1.json").write_text("{bad")
    res = invoke("eval", "--checkpoint", LETTER, "--tasks", "dnf", "--seeds", "1",
                 "--episodes", 2, "--out", tmp_path)  # fmt: skip
    refused(res, "dnf-1.json: not a JSON file", "delete it to evaluate again")
    assert (tmp_path / "dnf-1.json").read_text() == "{bad"
    refused(invoke("experiment", "curve", "--csv", tmp_path / "none.csv", "--out", tmp_path),
            "none.csv: no such file")  # fmt: skip
