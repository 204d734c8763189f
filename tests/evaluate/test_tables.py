"""Results tables (`fdo.evaluate.tables`, ``fdo eval --seeds ... --out``): every episode on file,
a summary with the peers' published numbers beside ours."""

from pathlib import Path

from fdo.evaluate.peers import peer_cells, peers_of_task
from fdo.evaluate.records import load_records
from tests.cli.helpers import invoke

ROOT = Path(__file__).resolve().parents[2]


def test_a_table_of_a_task_set_over_seeds(tmp_path):
    out = tmp_path / "table"
    ckpt = ROOT / "checkpoints/letterworld.pt"
    result = invoke("eval", "--checkpoint", ckpt, "--tasks", "deepltl-letter", "--episodes", 2,
                    "--seeds", "1001-1002", "--out", out)  # fmt: skip
    assert result.exit_code == 0, result.output
    files = sorted(p.name for p in out.glob("*.json"))
    assert files == [f"deepltl-letter-{k}-{s}.json" for k in range(1, 6) for s in (1001, 1002)]
    settings, episodes = load_records(out / "deepltl-letter-4-1002.json")
    assert settings["seed"] == 1002 and len(episodes) == 2
    summary = (out / "summary.md").read_text()
    assert "--seeds 1001-1002" in summary and "| DeepLTL | GCRL-LTL | LTL2Action |" in summary
    assert "0.969 / 12.1" in summary  # DeepLTL's fourth LetterWorld task, beside ours
    assert summary.count("\n| `") == 5  # a row per task


def test_the_peers_numbers_are_found_by_the_task_whatever_its_parentheses():
    cells = peer_cells("flatworld")["deepltl-flat-4"]
    found = peers_of_task("ltl:(((!yellow & !orange) U (green & blue)) & (!green U magenta))")
    assert found == (("DeepLTL", "GCRL-LTL", "LTL2Action"), cells)
    assert found[1][0] == "0.860 / 43.9" and peer_cells("flatworld")["deepltl-flat-2"][1] == (
        "0.000 / –"
    )
    assert peers_of_task("GF red & GF yellow & GF orange & G !blue")[1] == ("10.94 ± 1.23", "–")
    assert peers_of_task("a ; b") is None


def test_bad_seeds_and_a_table_without_a_folder_are_named(tmp_path):
    ckpt = ROOT / "checkpoints/letterworld.pt"
    bad = invoke("eval", "--checkpoint", ckpt, "--seeds", "3-x", "--out", tmp_path)
    assert bad.exit_code == 2 and "--seeds takes a range" in bad.output
    lone = invoke("eval", "--checkpoint", ckpt, "--seeds", "1,2")
    assert lone.exit_code == 2 and "give --out" in lone.output
