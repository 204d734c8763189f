"""``fdo experiment curve``: learning curves from runs' snapshots (`fdo.evaluate.snapshots`),
drawn by `fdo.viz.curves.plot_snapshot_curves`."""

from __future__ import annotations

from pathlib import Path

import typer

from fdo.cli.common import check_writable, fail, fail_write

DEV_SEED = 7
"""The development seed curves are evaluated on by default (headline tables use 1001-1003)."""


def _labelled(spec: str, flag: str, what: str) -> tuple[str, Path]:
    label, sep, value = spec.partition("=")
    if not sep or not label or not value:
        fail(f"{flag} {spec!r}: give LABEL={what}")
    return label, Path(value)


def curve(
    runs: list[str],
    tasks_spec: str,
    out: Path | None,
    episodes: int,
    seed: int | None,
    every: int,
    csv_files: list[str],
    evals: list[str],
    env: str | None,
    device,
) -> None:
    """Every snapshot of each run evaluated on the tasks, rows of earlier curves and runs'
    evaluations joined; ``curve.csv``, ``curve.png`` and ``curve.svg`` in ``out``."""
    from fdo.agents import load_agent
    from fdo.evaluate import evaluate
    from fdo.evaluate.snapshots import (
        first_solved,
        read_curve,
        read_evals,
        snapshot_curve,
        snapshots,
        write_curve,
    )
    from fdo.evaluate.tables import table_tasks
    from fdo.evaluate.zero_shot import UnsolvableTask, resolve_world, task_sampler
    from fdo.logic import FormulaError
    from fdo.planner import PlannerConfig
    from fdo.viz.curves import plot_snapshot_curves

    if out is None:
        fail("curve: give --out FOLDER for curve.csv and curve.png")
    check_writable(out, directory=True)
    seed = DEV_SEED if seed is None else seed
    tasks = table_tasks(tasks_spec)
    named = {label: run for label, run in (_labelled(s, "--runs", "RUN") for s in runs)}
    rows: list[dict] = []
    try:
        for path in csv_files:
            rows += read_curve(Path(path), tasks)
        for spec in evals:
            rows += read_evals(*_labelled(spec, "--evals", "evals.csv"), tasks)
        for label, run in named.items():  # every run and task checked before the first episode
            if not run.is_dir():
                fail(f"--runs {label}={run}: no such directory")
            first = load_agent(snapshots(run, every)[0][1])
            world = resolve_world(first, env, str(run))
            for text in tasks.values():
                task_sampler(text, first.space.propositions, world)
        if not rows and not named:
            fail("curve: nothing to draw; give --runs LABEL=RUN, --evals or --csv")
        out.mkdir(parents=True, exist_ok=True)

        def evaluate_snapshot(path: Path, text: str):
            agent = load_agent(path, device)
            world = resolve_world(agent, env, str(path))
            return evaluate(
                agent, world, text, episodes, seed, planner=PlannerConfig.for_agent(agent)
            )

        rows += snapshot_curve(
            named, tasks, evaluate_snapshot, every,
            report=lambda row: typer.echo(_line(row, tasks), err=True),
        )  # fmt: skip
        write_curve(rows, out / "curve.csv")
        written = plot_snapshot_curves(
            rows, tasks, out, f"zero-shot success ({episodes} episodes, seed {seed})"
        )
    except FormulaError as err:
        fail(f"bad task formula: {err}")
    except (FileNotFoundError, ValueError, UnsolvableTask) as err:
        fail(str(err))
    except OSError as err:
        fail_write(err, out)
    typer.echo(f"wrote {out / 'curve.csv'}, " + ", ".join(str(p) for p in written))
    solved = first_solved([r for r in rows if r["run"] == rows[0]["run"]], tasks)
    if solved is None:
        typer.echo(f"{rows[0]['run']}: no snapshot reaches success 0.95 on every task")
    else:
        when = f", {solved['seconds'] / 60:.1f} min of training" if solved.get("seconds") else ""
        typer.echo(
            f"{rows[0]['run']}: every task >= 0.95 first at {solved['env_steps']:,} env steps{when}"
        )


def _line(row: dict, tasks: dict) -> str:
    scores = " ".join(f"{name} {row[name]:.3f}" for name in tasks)
    return f"{row['run']} at {row['env_steps']:,} steps: {scores}"
