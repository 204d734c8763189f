"""What every command shares: how it refuses bad input (``error: ...`` on stderr, exit status 2,
no traceback) and the check that an output path can be written, made before any work starts."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import NoReturn

import typer


def fail(message: str) -> NoReturn:
    """Print ``error: message`` to stderr and exit with status 2 (bad input)."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def _probe_directory(folder: Path) -> None:
    """Create and remove a file in ``folder``: the only test that also holds for root, read-only
    mounts and pseudo file systems such as /proc (``os.access`` says yes to all of them)."""
    fd, name = tempfile.mkstemp(prefix=".fdo-write-check-", dir=folder)
    os.close(fd)
    os.unlink(name)


def _why_not(path: Path, directory: bool) -> str | None:
    try:
        if path.exists():
            if directory:
                if not path.is_dir():
                    return "it exists and is not a directory"
                _probe_directory(path)
            else:
                if path.is_dir():
                    return "it is an existing directory"
                with open(path, "ab"):  # opens for writing, changes nothing
                    pass
            return None
        parent = path.absolute().parent
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir():
            return f"{parent} is not a directory"
        try:
            _probe_directory(parent)
        except OSError as err:
            return f"cannot create files in {parent} ({err.strerror or err})"
    except OSError as err:
        return err.strerror or str(err)
    return None


def check_writable(path: Path | str | None, directory: bool = False) -> None:
    """Refuse (``fail``) an output that could not be written: an existing directory where a file
    goes (or a file where a folder goes), a path under a file, a read-only or pseudo file system.
    Missing folders are fine: the command makes them when it writes. Nothing is left behind.
    None (no output asked for) passes."""
    if path is None:
        return
    why = _why_not(Path(path), directory)
    if why is not None:
        fail(f"cannot write {path}: {why}")
