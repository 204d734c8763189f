"""Shared by the command-line tests: the shipped checkpoints, and the check that a command refused
its input the way every command does (``error: ...`` on stderr, exit status 2, no traceback)."""

from pathlib import Path

from typer.testing import CliRunner

ROOT = Path(__file__).resolve().parents[2]
LETTER = str(ROOT / "checkpoints" / "letter.pt")
ROOM = str(ROOT / "checkpoints" / "room.pt")


def invoke(*args):
    from fdo.cli.main import app

    return CliRunner().invoke(app, [str(a) for a in args])


def refused(result, *needles: str, usage: bool = False) -> None:
    """Exit status 2 without a traceback, with ``error: ...`` (or, for ``usage``, typer's own
    'Invalid value' message) naming every needle."""
    out = result.output
    assert result.exit_code == 2, out
    assert result.exception is None or isinstance(result.exception, SystemExit), out
    assert "Traceback" not in out, out
    assert ("Invalid value" in out) if usage else ("error: " in out), out
    for needle in needles:
        assert needle in out, f"{needle!r} not in:\n{out}"
