"""Learning curves of experiment grids and training runs, as in the paper's Figures 5, 7 and 9.

Reads ``RUN_DIR/<world>/<variant>/seed<k>/evals.csv`` of a grid and ``RUN/evals.csv`` of a
``fdo train`` run (``fdo.agents.run``), and for every metric draws one figure, a panel per (task
family found, world), a line per variant or run: the mean over seeds against env steps, shaded
by one standard error; success on a fixed [0, 1] axis, and in a world without an exact optimum
(Navigation) the ratio named for what it is, bound / steps. The caption gives the episodes per
point and the evaluation seed (the runs' config.json). ``results.md`` tabulates each variant's
final evaluation: mean over seeds with a 95% Student-t confidence interval.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from fdo.evaluate.records import mean_ci_over_seeds
from fdo.viz.evals import METRICS, Configs, Runs, exact_optimum, load_dirs


def _steps_label(x: float, _pos=None) -> str:
    """Env-step ticks as 200k / 1.5M, which stay readable however many there are."""
    if abs(x) >= 1e6:
        return f"{x / 1e6:g}M"
    if abs(x) >= 1e3:
        return f"{x / 1e3:g}k"
    return f"{x:g}"


FAMILY_NAMES = {"dnf": "DNF", "recursive": "Rec."}


def family_label(family: str) -> str:
    """How a task family is titled: ``DNF``, ``Rec.``, ``long d=6`` (A.6), else its name."""
    if family.startswith("long:"):
        return f"long d={family.removeprefix('long:')}"
    return FAMILY_NAMES.get(family, family)


def _family_order(family: str) -> tuple:
    """DNF, Rec., then the other families by name, long:D by increasing D."""
    known = list(FAMILY_NAMES)
    if family in known:
        return (0, known.index(family), "", 0)
    head, _, tail = family.partition(":")
    return (1, 0, head, int(tail)) if tail.isdigit() else (1, 0, family, -1)


@dataclass
class Curve:
    """One metric of one (world, family, variant) over seeds."""

    steps: np.ndarray  # env steps evaluated by at least one seed
    mean: np.ndarray
    se: np.ndarray  # standard error over seeds (0 where only one seed has the point)
    seeds: np.ndarray  # seeds contributing to each point


def curve(per_seed: dict[int, dict], family: str, metric: str) -> Curve:
    points: dict[int, list[float]] = defaultdict(list)
    for evals in per_seed.values():
        for (fam, step), values in evals.items():
            if fam == family and metric in values:  # not a value skipped as non-finite
                points[step].append(values[metric])
    steps = np.array(sorted(points), dtype=np.int64)
    vals = [np.array(points[s]) for s in steps]
    mean = np.array([v.mean() for v in vals])
    se = np.array([v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else 0.0 for v in vals])
    return Curve(steps, mean, se, np.array([len(v) for v in vals]))


def _families(runs) -> list[str]:
    found = {fam for per_seed in runs.values() for ev in per_seed.values() for fam, _ in ev}
    return sorted(found, key=_family_order)


def _ordered(keys) -> list[str]:
    """Worlds or variants in a stable order, FDO first."""
    return sorted(set(keys), key=lambda k: (k != "fdo", k))


def cut(runs, at: int) -> dict:
    """The grid as it stood at ``at`` env steps: only the evaluations taken at or before it, so
    that runs of different lengths (one stopped early, one run further) compare at one budget."""
    cut_runs = {}
    for key, per_seed in runs.items():
        kept = {
            seed: {(fam, s): row for (fam, s), row in evals.items() if s <= at}
            for seed, evals in per_seed.items()
        }
        kept = {seed: evals for seed, evals in kept.items() if evals}
        if kept:
            cut_runs[key] = kept
    return cut_runs


def plot_grid(
    run_dir: Path,
    out_dir: Path | None = None,
    at: int | None = None,
    envs: list[str] | None = None,
) -> list[Path]:
    """One PNG and one SVG per metric, and ``results.md``; returns the files written. With
    ``at``, everything (curves and table) stops at ``at`` env steps (``cut``); with ``envs``,
    only those worlds of the grid are drawn."""
    return plot_dirs([run_dir], out_dir or run_dir, at, envs)


def plot_dirs(
    folders: list[Path],
    out_dir: Path,
    at: int | None = None,
    envs: list[str] | None = None,
    warn: Callable[[str], None] | None = None,
) -> list[Path]:
    """`plot_grid` of ``fdo train`` run folders and experiment grids (`load_dirs`) together."""
    configs: Configs = {}
    runs = load_dirs(folders, configs, warn)
    named = ", ".join(str(f) for f in folders)
    return plot_runs(runs, Path(out_dir), at, envs, named, configs)


def plot_runs(
    runs: Runs,
    out_dir: Path,
    at: int | None = None,
    envs: list[str] | None = None,
    run_dir: str = "the runs",
    configs: Configs | None = None,
) -> list[Path]:
    """`plot_grid` of runs already read: (world, variant) -> seed -> `read_evals` of a run;
    ``configs`` (their config.json) give the figures' caption: the episodes per point and the
    evaluation seed."""
    from matplotlib.figure import Figure  # no pyplot: no global state, the Agg canvas
    from matplotlib.lines import Line2D
    from matplotlib.ticker import FuncFormatter

    if envs:
        found = sorted({w for w, _ in runs})
        missing = sorted(set(envs) - set(found))
        if missing:
            raise ValueError(
                f"{run_dir} has no world {', '.join(missing)}; it has {', '.join(found)}"
            )
        runs = {key: per_seed for key, per_seed in runs.items() if key[0] in envs}
    if at is not None:
        if at < 1:
            raise ValueError(f"at must be a positive number of env steps, got {at}")
        runs = cut(runs, at)
        if not runs:
            raise ValueError(f"no evaluation of {run_dir} was taken at or before {at:,} steps")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    worlds = _ordered(w for w, _ in runs)
    variants = _ordered(v for _, v in runs)
    families = _families(runs)
    colours = {v: f"C{i}" for i, v in enumerate(variants)}
    configs = {key: found for key, found in (configs or {}).items() if key in runs}
    exact = {w: _exact_world(w, configs) for w in worlds}
    note = evaluations_note(runs, configs)
    several = any(len(per_seed) > 1 for per_seed in runs.values())
    band = "mean over seeds, shaded ± 1 standard error" if several else ""
    written = []
    for metric in METRICS:
        fig = Figure(figsize=(4 * len(worlds), 3 * len(families) + 0.5), layout="constrained")
        title = [f"zero-shot {_metric_title(metric, exact)}", note, band]
        fig.suptitle("\n".join(t for t in title if t), fontsize="small")
        axes = fig.subplots(len(families), len(worlds), squeeze=False)
        for row, family in enumerate(families):
            for col, world in enumerate(worlds):
                ax = axes[row][col]
                for variant in variants:
                    if (world, variant) not in runs:
                        continue
                    c = curve(runs[(world, variant)], family, metric)
                    if not len(c.steps):  # a variant without this family (or its values)
                        continue
                    ax.plot(
                        c.steps,
                        c.mean,
                        color=colours[variant],
                        label=variant,
                        marker="o",
                        ms=3,
                        clip_on=metric != "success",  # a point at 0 or 1 drawn whole
                        in_layout=False,  # (unclipped, it would count in the layout)
                    )
                    ax.fill_between(
                        c.steps, c.mean - c.se, c.mean + c.se, color=colours[variant], alpha=0.2
                    )
                ax.set_title(f"{world}: {family_label(family)}")
                ax.set_xlabel("environment steps")
                ax.xaxis.set_major_formatter(FuncFormatter(_steps_label))
                ax.set_ylabel(metric if metric != "optimality" or exact[world] else RATIO)
                if metric == "success":  # a rate: one scale for every panel and run
                    ax.set_ylim(0, 1)
                ax.grid(alpha=0.3)
        # one entry per variant, drawn from its colour: also those run on some worlds only
        handles = [Line2D([], [], color=colours[v], marker="o", ms=3) for v in variants]
        # about three entries fit a 4-inch panel's width; more wrap onto further rows
        ncols = max(1, min(len(variants), 3 * len(worlds)))
        fig.legend(handles, variants, loc="outside lower center", ncols=ncols)
        for ext in ("png", "svg"):
            path = out_dir / f"{metric}.{ext}"
            _write_whole(path, lambda fh, f=fig, ext=ext: f.savefig(fh, format=ext, dpi=120))
            written.append(path)
    path = out_dir / "results.md"
    table = results_table(runs, at, exact, note).encode()
    _write_whole(path, lambda fh: fh.write(table))
    written.append(path)
    return written


def _write_whole(path: Path, write: Callable[[BinaryIO], object]) -> None:
    """``write`` into ``path`` through a temporary file beside it and a rename, so that a full
    disk leaves the old file, or none, never a partial one; an OSError names ``path``."""
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes it private; a figure is not
        os.replace(tmp, path)
    except BaseException as err:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise OSError(err.errno, err.strerror or str(err), str(path)) from err
        raise


RATIO = "bound / steps"
"""The yardstick's ratio where a world has no exact optimum (Navigation): not an optimality."""


def _exact_world(world: str, configs: Configs) -> bool:
    """Whether a world of the plot has an exact optimum: by its runs' configured env, else by
    its name."""
    envs = {
        c["env"] for (w, _), found in configs.items() if w == world for c in found if "env" in c
    }
    return all(exact_optimum(str(e)) for e in envs) if envs else exact_optimum(world)


def _metric_title(metric: str, exact: dict[str, bool]) -> str:
    if metric != "optimality" or all(exact.values()):
        return metric
    if not any(exact.values()):
        return f"{RATIO}\n(no exact optimum: the yardstick's lower bound over the steps)"
    return f"optimality, or {RATIO} where a world has no exact optimum"


def _values(found: set, spec: str = ",") -> str:
    return " or ".join(f"{v:{spec}}" for v in sorted(found))


def evaluations_note(runs: Runs, configs: Configs) -> str:
    """The episodes behind each point and the evaluation seed, from the runs' config.json (the
    episodes from evals.csv where no config says); "" where neither is known."""
    found = [c for cs in configs.values() for c in cs]
    episodes = {c["eval_episodes"] for c in found if isinstance(c.get("eval_episodes"), int)}
    if not episodes:
        episodes = {
            int(row["episodes"])
            for per_seed in runs.values()
            for evals in per_seed.values()
            for row in evals.values()
            if row.get("episodes", 0) >= 1
        }
    seeds = {c["eval_seed"] for c in found if isinstance(c.get("eval_seed"), int)}
    parts = []
    if episodes:
        parts.append(f"each point: {_values(episodes)} episodes per task family")
    if seeds:
        parts.append(f"evaluation seed {_values(seeds, 'd')}")
    return ", ".join(parts)


def _final(per_seed: dict[int, dict], family: str) -> tuple[dict[str, np.ndarray], set[int]]:
    """Each seed's last evaluation of ``family`` (per metric: the last with a value), and the
    steps the last evaluations were taken at."""
    finals: dict[str, list[float]] = {m: [] for m in METRICS}
    at = set()
    for evals in per_seed.values():
        steps = [s for fam, s in evals if fam == family]
        if steps:
            at.add(max(steps))
        for m in METRICS:
            kept = [s for s in steps if m in evals[(family, s)]]
            if kept:
                finals[m].append(evals[(family, max(kept))][m])
    return {m: np.array(v) for m, v in finals.items()}, at


def results_table(
    runs, at: int | None = None, exact: dict[str, bool] | None = None, note: str = ""
) -> str:
    which = "last evaluation" if at is None else f"last evaluation at or before {at:,} env steps"
    exact = exact or {}
    ratio = "optimality"
    if exact and not any(exact.values()):
        ratio = RATIO
    elif not all(exact.values()):
        ratio = f"optimality ({RATIO} without an exact optimum)"
    lines = [
        "# Final zero-shot results",
        "",
        f"Each run's {which}; mean over seeds ± the half-width of a 95% Student-t "
        "confidence interval (none with one seed).",
        "",
        *([f"Evaluations: {note}.", ""] if note else []),
        f"| world | tasks | method | seeds | final steps | success | return | {ratio} |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for world in _ordered(w for w, _ in runs):
        for family in _families(runs):
            for variant in _ordered(v for w, v in runs if w == world):
                per_seed = runs[(world, variant)]
                final, steps = _final(per_seed, family)
                seeds = sum(any(f == family for f, _ in ev) for ev in per_seed.values())
                cells = " | ".join(mean_ci_over_seeds(final[m]) for m in METRICS)
                shown = ", ".join(f"{s:,}" for s in sorted(steps))
                lines.append(
                    f"| {world} | {family_label(family)} | {variant} | "
                    f"{seeds} | {shown} | {cells} |"
                )
    return "\n".join(lines) + "\n"


def plot_snapshot_curves(
    rows: list[dict], tasks: dict[str, str], out_dir: Path, ylabel: str, level: float = 0.95
) -> list[Path]:
    """``curve.png`` and ``curve.svg`` of `fdo.evaluate.snapshots` rows: a panel per task (at
    most three a row), a line per run, success against env steps, ``level`` dashed."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

    runs = list(dict.fromkeys(r["run"] for r in rows))
    cols = min(3, len(tasks))
    lines = -(-len(tasks) // cols)
    fig = Figure(figsize=(4.5 * cols, 3.4 * lines + 0.4), layout="constrained")
    axes = fig.subplots(lines, cols, squeeze=False).ravel()
    for ax, (name, text) in zip(axes, tasks.items()):
        for i, label in enumerate(runs):
            mine = sorted((r for r in rows if r["run"] == label), key=lambda r: r["env_steps"])
            x = [r["env_steps"] for r in mine]
            ax.plot(x, [float(r[name]) for r in mine], "o-", ms=3, color=f"C{i}", label=label)
        ax.axhline(level, color="grey", lw=0.8, ls="--")
        shown = text.removeprefix("ltl:")
        ax.set_title(name if shown == name or len(shown) > 48 else f"{name}: {shown}", fontsize=8)
        ax.set_xlabel("environment steps")
        ax.xaxis.set_major_formatter(FuncFormatter(_steps_label))
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    for ax in axes[len(tasks) :]:
        ax.set_visible(False)
    axes[0].set_ylabel(ylabel)
    axes[0].legend(fontsize=7, loc="lower right")
    out_dir = Path(out_dir)
    written = []
    for ext in ("png", "svg"):
        path = out_dir / f"curve.{ext}"
        _write_whole(path, lambda fh, ext=ext: fig.savefig(fh, format=ext, dpi=120))
        written.append(path)
    return written
