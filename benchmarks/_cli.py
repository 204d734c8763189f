"""What the benchmark scripts share: how they refuse bad input, as the ``fdo`` command does
(``error: ...``, one line on stderr, exit status 2, no traceback).

A script checks its arguments before any long work and raises ``ValueError`` naming the
problem; its ``if __name__ == "__main__":`` block runs ``main`` through `run`, which turns that
(and a file that cannot be read or written, ``OSError``) into the one-line refusal. The import
lives in that block, so a test that loads a script by its path (no ``benchmarks/`` on
``sys.path``) needs nothing from here.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import NoReturn


def fail(message: str) -> NoReturn:
    """Print ``error: message`` to stderr and exit with status 2 (bad input)."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def run(main: Callable[..., object], *args) -> None:
    """``main(*args)``, with a ``ValueError`` or ``OSError`` it raises refused by `fail`."""
    try:
        main(*args)
    except BrokenPipeError:  # output piped into `head`: not bad input
        raise
    except OSError as err:
        if err.filename is not None and err.strerror:
            fail(f"{err.filename}: {err.strerror}")
        fail(str(err))
    except ValueError as err:
        fail(str(err))
