"""``fdo experiment``: run one of the paper's grids (methods x worlds x seeds), resumably; draw
Figure 10 (``fig10``: option value heat maps) from a trained checkpoint; evaluate runs'
snapshots into learning curves (``curve``, `fdo.cli.curve_cmd`); evaluate a grid's final agents,
paired against a reference (``final``), or compare two evaluations (``paired``,
`fdo.cli.final_cmd`)."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from fdo.cli.common import (
    check_writable,
    device_option,
    fail_write,
    resolve_device_option,
    seed_list,
)
from fdo.cli.config_options import comma_names


def _parse_set(items: list[str]) -> dict:
    """``KEY=VALUE`` pairs; values are read as JSON where they parse (numbers, true, lists),
    a tuple field's as a tuple (``hidden=64,64``, ``[64,64]`` or ``(64, 64)``)."""
    from fdo.agents.config import DQNConfig, PPOConfig, TrainConfig
    from fdo.cli.config_options import tuple_fields

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise typer.BadParameter(f"--set expects KEY=VALUE, got {item!r}")
        try:
            out[key.replace("-", "_")] = json.loads(value)
        except json.JSONDecodeError:
            out[key.replace("-", "_")] = value
    try:
        return tuple_fields((TrainConfig, DQNConfig, PPOConfig), out)
    except ValueError as err:
        raise typer.BadParameter(str(err)) from None


def _seeds(text: str) -> int | list[int]:
    """``5`` (seeds 0 .. 4), ``3-4`` (a range, both ends included) or ``1,3`` (a list)."""
    if text.strip().isdigit() and int(text) >= 1:
        return int(text)
    chosen = None if text.strip().isdigit() else seed_list(text)
    if chosen is None:
        raise typer.BadParameter(
            f"--seeds takes a count (5: seeds 0-4), a range (3-4) or a list (1,3); got {text!r}"
        )
    return chosen


def experiment(
    name: str = typer.Argument(
        ...,
        help="grid: fig5, fig7, fig8, fig9 or fig11; fig10 (heat maps); curve (runs' "
        "snapshots evaluated: curve.csv, curve.png); final (a grid's final agents on fresh "
        "episodes: final.md); paired (two evaluations of the same episodes, A - B)",
    ),
    out: Path | None = typer.Option(
        None,
        help="output folder: OUT/<world>/<method>/seed<k> (fig10: default runs/fig10; curve: for "
        "curve.csv and curve.png; final: the grid to evaluate)",
    ),
    seeds: str | None = typer.Option(
        None,
        help="per world and method: N (seeds 0 .. N-1, default 5), a range A-B or a list A,B; "
        "final: the evaluation seeds as fdo eval takes them, a seed, a range or a list "
        "(default 1001-1003)",
    ),
    steps: int | None = typer.Option(None, min=1, help="env steps per run (default: preset)"),
    workers: int | None = typer.Option(
        None,
        min=1,
        help="parallel runs (default: one per core); on Ray, the CPUs of the local instance",
    ),
    backend: str = typer.Option("local", help="'local' (process pool) or 'ray'"),
    address: str | None = typer.Option(None, help="Ray cluster to join (default: start one)"),
    envs: str | None = typer.Option(None, help="only these worlds, comma-separated"),
    methods: str | None = typer.Option(None, help="only these methods, comma-separated"),
    set_: list[str] = typer.Option(
        [], "--set", help="config field for every run, KEY=VALUE (repeatable)"
    ),
    checkpoint: Path | None = typer.Option(None, help="fig10: the trained agent to draw"),
    seed: int | None = typer.Option(
        None,
        min=0,
        help="fig10: seed of the layout draw (default 0); curve: evaluation seed "
        "(default 7, a development seed)",
    ),  # fmt: skip
    runs: list[str] = typer.Option(
        [], "--runs", help="curve: LABEL=RUN, a run of fdo train --snapshot-every N (repeatable)"
    ),
    tasks: str = typer.Option(
        "dnf,recursive",
        help="curve, final: the tasks, as fdo eval --out takes them (a set, families)",
    ),
    episodes: int | None = typer.Option(
        None,
        min=1,
        help="curve: episodes per task and snapshot (default 100); final: per task "
        "and evaluation seed (default 500)",
    ),  # fmt: skip
    every: int = typer.Option(0, min=0, help="curve: only snapshots at multiples of this"),
    csv_files: list[str] = typer.Option(
        [], "--csv", help="curve: rows of an earlier curve.csv to draw beside (repeatable)"
    ),
    evals: list[str] = typer.Option(
        [], "--evals", help="curve: LABEL=evals.csv, a run's own evaluations while training"
    ),
    env: str | None = typer.Option(None, help="curve: world (default: the one trained on)"),
    reference: str = typer.Option("fdo", help="final: the method the others are paired against"),
    pairs: list[str] = typer.Option(
        [], "--pairs", help="paired: A.json:B.json, fdo eval --json files of the same episodes"
    ),
    device: str = device_option(),
) -> None:
    """Run a grid; finished runs are skipped, interrupted ones resume from their checkpoint.
    'fig10' instead draws heat maps of one option's value under different futures from
    --checkpoint (fig10.png, fig10.svg, fig10.json in OUT); 'curve' evaluates every snapshot
    of --runs on --tasks (curve.csv, curve.png in OUT); 'final' every run's agent of the grid
    OUT (final.md); 'paired' compares --pairs."""
    if name == "paired":
        from fdo.cli.final_cmd import paired

        paired(pairs)
        return
    torch_device = resolve_device_option(device)
    if name == "final":
        from fdo.cli.final_cmd import final

        chosen = None if seeds is None else seed_list(seeds)  # evaluation seeds, as fdo eval
        if seeds is not None and chosen is None:
            raise typer.BadParameter(
                f"--seeds takes a seed, a range A-B or a list A,B; got {seeds!r}"
            )
        final(out, tasks, episodes or 500, chosen, reference, torch_device)
        return
    if name == "fig10":
        check_writable(out or Path("runs/fig10"), directory=True)
        _fig10(checkpoint, out or Path("runs/fig10"), seed or 0, torch_device)
        return
    if name == "curve":
        from fdo.cli.curve_cmd import curve

        curve(runs, tasks, out, episodes or 100, seed, every, csv_files, evals, env, torch_device)
        return
    from fdo.evaluate.experiments import GRIDS, run_grid
    from fdo.evaluate.pool import RunsKilled, Terminated

    if name not in GRIDS:
        known = ", ".join([*GRIDS, "fig10"])
        raise typer.BadParameter(f"unknown experiment {name!r}; known: {known}")
    if out is None:
        raise typer.BadParameter("--out is required for a training grid")
    chosen_seeds = _seeds(seeds or "5")
    check_writable(out, directory=True)
    grid = GRIDS[name]
    typer.echo(f"{name}: {grid.description} -> {out}")

    def report(result) -> None:
        line = f"  {result.status:8s} {result.label}"
        if result.seconds:
            line += f"  ({result.seconds:.0f} s)"
        typer.echo(line)
        if result.error:
            typer.echo("    " + result.error.strip().replace("\n", "\n    "), err=True)

    try:
        results = run_grid(
            grid,
            out,
            chosen_seeds,
            steps,
            workers,
            backend,
            address,
            _parse_set(set_),
            comma_names(envs),
            comma_names(methods),
            on_result=report,
            device=torch_device,
        )
    except (RuntimeError, ValueError, TypeError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    except RunsKilled:
        typer.echo(
            "stopped at once: the runs in progress were killed; the same command resumes them "
            "from their last checkpoints",
            err=True,
        )
        raise typer.Exit(130) from None
    except (KeyboardInterrupt, Terminated):
        typer.echo(
            "stopped: the runs in progress saved a checkpoint and stopped with the grid; the "
            "same command resumes them",
            err=True,
        )
        raise typer.Exit(130) from None
    statuses = ("finished", "skipped", "failed", "stopped")
    count = {s: sum(r.status == s for r in results) for s in statuses}
    if not count["stopped"]:
        del count["stopped"]
    if count.get("stopped"):
        after = "; the same command resumes the stopped ones"
    else:
        after = "" if count["failed"] else f"; plot with: fdo plot {out}"
    typer.echo(f"{len(results)} runs: " + ", ".join(f"{n} {s}" for s, n in count.items()) + after)
    if count["failed"] or count.get("stopped"):
        raise typer.Exit(1)


def _fig10(checkpoint: Path | None, out: Path, seed: int, device=None) -> None:
    if checkpoint is None:
        raise typer.BadParameter("fig10 draws a trained agent: give --checkpoint PATH")
    from fdo.agents import load_agent
    from fdo.evaluate.fig10 import figure10

    try:
        agent = load_agent(checkpoint, device)
        written = figure10(agent, out, seed=seed, checkpoint=str(checkpoint))
    except (FileNotFoundError, ValueError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    except OSError as err:  # a full disk, say
        fail_write(err, out)
    for path in written:
        typer.echo(f"wrote {path}")
