"""``fdo task`` through the real command-line app."""

from __future__ import annotations

from typer.testing import CliRunner

from fdo.cli.main import app
from fdo.logic import parse, propositions

runner = CliRunner()


def invoke(*args: str):
    # Typer runs a lone registered command without its name; `show` may be absent in a checkout.
    prefix = ["task"] if len(app.registered_commands) > 1 else []
    return runner.invoke(app, [*prefix, *args])


def test_shows_a_task():
    result = invoke("a ; (b | c) ; (!d U e)")
    assert result.exit_code == 0, result.output
    out = result.output
    assert "a ; (b | c) ; (!d U e)" in out
    assert "a → b → e" in out and "a → c → e" in out
    assert "depth    3" in out
    assert "unsafe   none" in out
    assert "(F (a & X(" in out


def test_shows_unsafe_symbols():
    result = invoke("!d U e")
    assert result.exit_code == 0, result.output
    assert "unsafe   d" in result.output


def test_bad_formula_points_at_the_error():
    result = invoke("a ; (b | c")
    assert result.exit_code == 2
    lines = result.output.splitlines()
    text_line = next(i for i, line in enumerate(lines) if line.strip() == "a ; (b | c")
    assert lines[text_line + 1].index("^") == lines[text_line].index("a") + len("a ; (b | c")
    assert "position 10" in result.output


def test_samples_are_seeded():
    first = invoke("--sample", "dnf", "--n", "3", "--seed", "0")
    assert first.exit_code == 0, first.output
    assert [line[:2] for line in first.output.splitlines()] == ["1.", "2.", "3."]
    assert first.output == invoke("--sample", "dnf", "--n", "3", "--seed", "0").output
    assert first.output != invoke("--sample", "dnf", "--n", "3", "--seed", "1").output


def test_sample_kinds_and_props():
    recursive = invoke("--sample", "recursive", "--n", "2", "--props", "x,y,z")
    assert recursive.exit_code == 0, recursive.output
    for line in recursive.output.splitlines():
        task_text, _, depth_text = line.split(". ", 1)[1].partition("   ")
        assert propositions(parse(task_text)) <= {"x", "y", "z"}
        assert depth_text.startswith("(depth ")
    sequence = invoke("--sample", "sequence", "--n", "2", "--length", "4")
    assert sequence.exit_code == 0
    assert all(line.count("→") == 3 for line in sequence.output.splitlines())


def test_needs_a_formula_or_a_sample():
    assert invoke().exit_code == 2
    assert invoke("a", "--sample", "dnf").exit_code == 2
    assert invoke("--sample", "nonsense").exit_code == 2
