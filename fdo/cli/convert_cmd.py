"""``fdo convert``: rewrite a checkpoint of an older fdo, which pickled the trainer, in today's
weights-only format. Unpickling runs whatever the file says: only for files you trust."""

from __future__ import annotations

from pathlib import Path

import typer

from fdo.cli.common import check_writable, fail


def convert(
    source: Path = typer.Argument(..., help="an older fdo's checkpoint.pt"),
    target: Path = typer.Argument(..., help="where to write it in today's format"),
    trust: bool = typer.Option(
        False, "--trust", help="confirm that you trust the file: converting unpickles it"
    ),
) -> None:
    """Convert an older resumable checkpoint; resume training from TARGET with --resume."""
    from fdo.agents.checkpoint import CheckpointError, convert_legacy_checkpoint

    if not trust:
        fail(
            "converting unpickles the file, which runs any code it holds; pass --trust if you "
            "know where it came from"
        )
    if not source.is_file():
        fail(f"no checkpoint at {source}")
    if source.resolve() == target.resolve():
        fail("write the converted file beside the old one, not over it")
    check_writable(target)
    try:
        what = convert_legacy_checkpoint(source, target, trust=True)
    except CheckpointError as err:
        fail(str(err))
    except Exception as err:  # an unreadable old file
        fail(f"{source}: cannot convert ({type(err).__name__}: {err})")
    typer.echo(f"wrote {target} ({what})")
