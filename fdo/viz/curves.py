"""Learning curves of an experiment grid, as in the paper's Figures 5, 7 and 9.

Reads ``RUN_DIR/<world>/<variant>/seed<k>/evals.csv`` (``fdo.agents.run``), and for every
metric draws one figure, a panel per (task family found, world), a line per variant: the mean over
seeds against env steps, shaded by one standard error. ``results.md`` tabulates each variant's
final evaluation: mean over seeds with a 95% Student-t confidence interval.
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np


def _steps_label(x: float, _pos=None) -> str:
    """Env-step ticks as 200k / 1.5M, which stay readable however many there are."""
    if abs(x) >= 1e6:
        return f"{x / 1e6:g}M"
    if abs(x) >= 1e3:
        return f"{x / 1e3:g}k"
    return f"{x:g}"


METRICS = ("success", "return", "optimality")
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


# Student t quantiles t_{0.975, df} for df = 1..30; beyond, a first-order expansion around z.
_T975 = (
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
    2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
)  # fmt: skip


def t975(df: int) -> float:
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959964
    return z + (z**3 + z) / (4 * df)


@dataclass
class Curve:
    """One metric of one (world, family, variant) over seeds."""

    steps: np.ndarray  # env steps evaluated by at least one seed
    mean: np.ndarray
    se: np.ndarray  # standard error over seeds (0 where only one seed has the point)
    seeds: np.ndarray  # seeds contributing to each point


def read_evals(path: Path) -> dict[tuple[str, int], dict[str, float]]:
    """(family, env_steps) -> metrics. A resumed run may have evaluated a step twice (after its
    last checkpoint, then again after the resume); the later row wins."""
    rows: dict[tuple[str, int], dict[str, float]] = {}
    with Path(path).open(newline="") as fh:
        for row in csv.DictReader(fh):
            rows[(row["family"], int(row["env_steps"]))] = {m: float(row[m]) for m in METRICS}
    return rows


def load_grid(run_dir: Path) -> dict[tuple[str, str], dict[int, dict]]:
    """(world, variant) -> seed -> that run's evaluations."""
    runs: dict[tuple[str, str], dict[int, dict]] = defaultdict(dict)
    for path in sorted(Path(run_dir).glob("*/*/seed*/evals.csv")):
        seed_dir = path.parent
        seed = int(seed_dir.name.removeprefix("seed"))
        runs[(seed_dir.parent.parent.name, seed_dir.parent.name)][seed] = read_evals(path)
    if not runs:
        raise FileNotFoundError(f"no <world>/<variant>/seed<k>/evals.csv under {run_dir}")
    return dict(runs)


def curve(per_seed: dict[int, dict], family: str, metric: str) -> Curve:
    points: dict[int, list[float]] = defaultdict(list)
    for evals in per_seed.values():
        for (fam, step), values in evals.items():
            if fam == family:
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
    return plot_runs(load_grid(run_dir), Path(out_dir or run_dir), at, envs, str(run_dir))


def plot_runs(
    runs: dict[tuple[str, str], dict[int, dict]],
    out_dir: Path,
    at: int | None = None,
    envs: list[str] | None = None,
    run_dir: str = "the runs",
) -> list[Path]:
    """`plot_grid` of runs already read: (world, variant) -> seed -> `read_evals` of a run."""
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
    written = []
    for metric in METRICS:
        fig = Figure(figsize=(4 * len(worlds), 3 * len(families)), layout="constrained")
        axes = fig.subplots(len(families), len(worlds), squeeze=False)
        for row, family in enumerate(families):
            for col, world in enumerate(worlds):
                ax = axes[row][col]
                for variant in variants:
                    if (world, variant) not in runs:
                        continue
                    c = curve(runs[(world, variant)], family, metric)
                    ax.plot(
                        c.steps, c.mean, color=colours[variant], label=variant, marker="o", ms=3
                    )
                    ax.fill_between(
                        c.steps, c.mean - c.se, c.mean + c.se, color=colours[variant], alpha=0.2
                    )
                ax.set_title(f"{world}: {family_label(family)}")
                ax.set_xlabel("environment steps")
                ax.xaxis.set_major_formatter(FuncFormatter(_steps_label))
                ax.set_ylabel(metric)
                ax.grid(alpha=0.3)
        # one entry per variant, drawn from its colour: also those run on some worlds only
        handles = [Line2D([], [], color=colours[v], marker="o", ms=3) for v in variants]
        # about three entries fit a 4-inch panel's width; more wrap onto further rows
        ncols = max(1, min(len(variants), 3 * len(worlds)))
        fig.legend(handles, variants, loc="outside lower center", ncols=ncols)
        for ext in ("png", "svg"):
            path = out_dir / f"{metric}.{ext}"
            fig.savefig(path, dpi=120)
            written.append(path)
    path = out_dir / "results.md"
    path.write_text(results_table(runs, at))
    written.append(path)
    return written


def _final(per_seed: dict[int, dict], family: str) -> tuple[dict[str, np.ndarray], set[int]]:
    """Each seed's last evaluation of ``family``, and the steps these were taken at."""
    finals, at = [], set()
    for evals in per_seed.values():
        steps = [s for fam, s in evals if fam == family]
        if steps:
            finals.append(evals[(family, max(steps))])
            at.add(max(steps))
    return {m: np.array([f[m] for f in finals]) for m in METRICS}, at


def mean_ci_over_seeds(x: np.ndarray) -> str:
    """A table cell: the mean of one value per seed ± the 95% Student-t half-width."""
    if len(x) == 0:
        return "–"
    if len(x) == 1:
        return f"{x[0]:.3f}"
    half = t975(len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return f"{x.mean():.3f} ± {half:.3f}"


def results_table(runs, at: int | None = None) -> str:
    which = "last evaluation" if at is None else f"last evaluation at or before {at:,} env steps"
    lines = [
        "# Final zero-shot results",
        "",
        f"Each run's {which}; mean over seeds ± the half-width of a 95% Student-t "
        "confidence interval (none with one seed).",
        "",
        "| world | tasks | method | seeds | final steps | success | return | optimality |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for world in _ordered(w for w, _ in runs):
        for family in _families(runs):
            for variant in _ordered(v for w, v in runs if w == world):
                per_seed = runs[(world, variant)]
                final, steps = _final(per_seed, family)
                cells = " | ".join(mean_ci_over_seeds(final[m]) for m in METRICS)
                shown = ", ".join(f"{s:,}" for s in sorted(steps))
                lines.append(
                    f"| {world} | {family_label(family)} | {variant} | "
                    f"{len(final['success'])} | {shown} | {cells} |"
                )
    return "\n".join(lines) + "\n"
