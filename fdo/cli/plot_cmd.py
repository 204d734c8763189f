"""``fdo plot``: learning curves and a results table of an experiment folder."""

from __future__ import annotations

from pathlib import Path

import typer

from fdo.cli.common import check_writable, fail
from fdo.cli.config_options import comma_names


def plot(
    run_dir: Path = typer.Argument(..., help="folder of an experiment (OUT of fdo experiment)"),
    out: Path | None = typer.Option(None, help="where to write (default: RUN_DIR)"),
    at: int | None = typer.Option(
        None,
        min=1,
        help="compare at one budget: curves and table stop at this many env steps (the table "
        "takes each run's last evaluation at or before it)",
    ),
    envs: str | None = typer.Option(None, help="only these worlds, comma-separated"),
) -> None:
    """Mean ± standard error over seeds against env steps, per world, task family and metric
    (PNG and SVG), and results.md with the final success, return and optimality (95% CI)."""
    from fdo.viz.curves import plot_grid

    check_writable(out or run_dir, directory=True)
    try:
        written = plot_grid(run_dir, out, at, comma_names(envs))
    except (FileNotFoundError, ValueError) as err:
        fail(str(err))
    for path in written:
        typer.echo(f"wrote {path}")
