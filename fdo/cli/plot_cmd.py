"""``fdo plot``: learning curves and a results table of ``fdo train`` runs and experiment grids."""

from __future__ import annotations

from pathlib import Path

import typer

from fdo.cli.common import check_writable, fail, fail_write
from fdo.cli.config_options import comma_names

SEVERAL_OUT = Path("plots")
"""Where the figures of several folders go unless --out says."""


def plot(
    run_dirs: list[Path] = typer.Argument(
        ...,
        help="one or more folders: a run of fdo train (its evals.csv: one curve), an "
        "experiment (OUT of fdo experiment: a curve per variant, over its seeds) or a folder "
        "of <world>-evals.csv files (runs' evaluations kept, e.g. docs/results/nav-rings)",
        show_default=False,
    ),
    out: Path | None = typer.Option(
        None, help=f"where to write (default: RUN_DIR for one folder, ./{SEVERAL_OUT} for several)"
    ),
    at: int | None = typer.Option(
        None,
        min=1,
        help="compare at one budget: curves and table stop at this many env steps (the table "
        "takes each run's last evaluation at or before it)",
    ),
    envs: str | None = typer.Option(None, help="only these worlds, comma-separated"),
) -> None:
    """Zero-shot learning curves against env steps, per world, task family and metric (PNG and
    SVG): a line per run of fdo train, or per variant of an experiment (mean ± standard error
    over its seeds); and results.md with the final success, return and optimality (95% CI)."""
    from fdo.viz.curves import plot_dirs

    out = out or (run_dirs[0] if len(run_dirs) == 1 else SEVERAL_OUT)
    check_writable(out, directory=True)
    try:
        written = plot_dirs(
            run_dirs, out, at, comma_names(envs), warn=lambda text: typer.echo(text, err=True)
        )
    except (FileNotFoundError, ValueError) as err:
        fail(str(err))
    except OSError as err:  # a full disk, say: the figure it names is not left half-written
        fail_write(err, out)
    for path in written:
        typer.echo(f"wrote {path}")
