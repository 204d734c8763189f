"""What every command shares: how it refuses bad input (``error: ...`` on stderr, exit status 2,
no traceback), the check that an output path can be written, made before any work starts, the
write of an output whole or not at all, and the ``--device`` the nets run on."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path
from typing import NoReturn

import typer


def fail(message: str) -> NoReturn:
    """Print ``error: message`` to stderr and exit with status 2 (bad input)."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def seed_list(text: str) -> list[int] | None:
    """``1001-1003`` (a range, both ends included), ``1001,1002`` (a list) or ``7`` (one seed),
    all >= 0; None if ``text`` is none of them (the caller says what it takes)."""
    try:
        if "-" in text and "," not in text:
            lo, hi = (int(x) for x in text.split("-", 1))
            if 0 <= lo <= hi:
                return list(range(lo, hi + 1))
        elif "-" not in text:
            chosen = [int(x) for x in text.split(",") if x.strip()]
            if chosen and min(chosen) >= 0:
                return chosen
    except ValueError:
        pass
    return None


DEVICE_HELP = (
    "where the nets run: auto (a CUDA GPU if torch sees one, else the CPU), cpu, cuda or "
    "cuda:N; the results of this project were measured on the CPU"
)


def device_option():
    """The ``--device`` option of the commands that run nets (default
    `fdo.nets.device.DEFAULT_DEVICE`, the CPU)."""
    from fdo.nets.device import DEFAULT_DEVICE

    return typer.Option(DEFAULT_DEVICE, "--device", help=DEVICE_HELP)


def resolve_device_option(spec: str):
    """The ``torch.device`` of ``--device``; a device that is not here is refused (``fail``)
    before any work starts: ``--device cuda: no CUDA device here (torch ..., built without
    CUDA)``."""
    from fdo.nets.device import DeviceError, resolve_device

    try:
        return resolve_device(spec)
    except DeviceError as err:
        fail(f"--device {spec.strip()}: {err.reason}")


def _probe_directory(folder: Path) -> None:
    """Create and remove a file in ``folder``: the only test that also holds for root, read-only
    mounts and pseudo file systems such as /proc (``os.access`` says yes to all of them)."""
    fd, name = tempfile.mkstemp(prefix=".fdo-write-check-", dir=folder)
    os.close(fd)
    os.unlink(name)


def _why_not(path: Path, directory: bool) -> str | None:
    try:
        try:
            os.stat(path)
        except OSError as err:
            if err.errno == errno.ELOOP:  # pathlib's exists() says a plain False
                return "a symbolic link loops" + ("" if path.is_symlink() else " on its way")
        if path.is_symlink() and not path.exists():  # dangling: the write creates its target
            path = Path(os.path.realpath(path))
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
    goes (or a file where a folder goes), a path under a file, a symbolic link that loops, a
    read-only or pseudo file system.
    Missing folders are fine: the command makes them when it writes. Nothing is left behind.
    None (no output asked for) passes."""
    if path is None:
        return
    why = _why_not(Path(path), directory)
    if why is not None:
        fail(f"cannot write {path}: {why}")


def why_write_failed(err: OSError) -> str:
    """The reason an OSError gives, in words (a full disk named as such)."""
    if err.errno in (errno.ENOSPC, errno.EDQUOT):
        return "no space left on the device"
    return err.strerror or str(err)


def fail_write(err: OSError, path: Path | str) -> NoReturn:
    """Refuse (``fail``) after ``err`` while writing ``path`` (or the file ``err`` names)."""
    told = err.strerror if err.strerror and err.filename is None else str(err)
    if told.startswith(("cannot write ", "could not write ")):  # already names the file
        fail(told)
    fail(f"cannot write {err.filename or path}: {why_write_failed(err)}")


def write_output(path: Path | str, data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all, or refuse (``fail``) naming the path: a
    regular file (or a symbolic link's target) through a temporary file beside it and a rename,
    so a full disk leaves the old file, or none, never a 0-byte or partial one; a device or pipe
    (``/dev/full``, ``/dev/stdout``) directly. Missing folders are made."""
    path = Path(path)
    target = Path(os.path.realpath(path))
    try:
        if target.exists() and not target.is_file():
            with open(target, "wb") as fh:
                fh.write(data)
            return
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes it private; an output is not
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as err:
        fail_write(err, path)
