"""``fdo convert``: rewrite a resumable checkpoint of an older fdo, which pickled the trainer, in
today's weights-only format. Only the classes an fdo trainer is made of are read from the file
(``fdo.agents.checkpoint.convert_legacy_checkpoint``): a file naming anything else is refused."""

from __future__ import annotations

import os
from pathlib import Path

import typer

from fdo.cli.common import check_writable, fail, fail_write


def convert(
    source: Path = typer.Argument(..., help="an older fdo's checkpoint.pt"),
    target: Path = typer.Argument(..., help="where to write it in today's format"),
) -> None:
    """Convert an older resumable checkpoint; resume training from TARGET with --resume."""
    from fdo.agents.checkpoint import CheckpointError, convert_legacy_checkpoint

    if not source.is_file():
        fail(f"no checkpoint at {source}")
    check_writable(target)  # first: a symbolic link loop there is named, not resolved
    if os.path.realpath(source) == os.path.realpath(target):
        fail("write the converted file beside the old one, not over it")
    try:
        what = convert_legacy_checkpoint(source, target)
    except CheckpointError as err:
        fail(str(err))
    except OSError as err:  # a full disk (CheckpointWriteError names it), a device
        fail_write(err, target)
    typer.echo(f"wrote {target} ({what})")
