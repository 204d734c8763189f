"""``fdo convert``: rewrite a resumable checkpoint of an older fdo, which pickled the trainer, in
today's weights-only format. Only the classes an fdo trainer is made of are read from the file
(``fdo.agents.checkpoint.convert_legacy_checkpoint``): a file naming anything else is refused."""

from __future__ import annotations

from pathlib import Path

import typer

from fdo.cli.common import check_writable, fail


def convert(
    source: Path = typer.Argument(..., help="an older fdo's checkpoint.pt"),
    target: Path = typer.Argument(..., help="where to write it in today's format"),
) -> None:
    """Convert an older resumable checkpoint; resume training from TARGET with --resume."""
    from fdo.agents.checkpoint import CheckpointError, convert_legacy_checkpoint

    if not source.is_file():
        fail(f"no checkpoint at {source}")
    if source.resolve() == target.resolve():
        fail("write the converted file beside the old one, not over it")
    check_writable(target)
    try:
        what = convert_legacy_checkpoint(source, target)
    except CheckpointError as err:
        fail(str(err))
    typer.echo(f"wrote {target} ({what})")
