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

import csv
import json
import math
import os
import sys
import tempfile
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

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


REQUIRED = ("env_steps", "family", *METRICS)
"""The columns of an ``evals.csv`` that the curves need."""
EXTRA = ("episodes", "success_ci", "return_ci", "optimality_ci")
"""Further columns kept where a file has them (the episodes per point, the 95% half-widths)."""


def _stderr(text: str) -> None:
    print(text, file=sys.stderr)


def _lines(numbers: list[int]) -> str:
    shown = ", ".join(str(n) for n in numbers[:5])
    return f"line{'s' * (len(numbers) > 1)} {shown}" + (", ..." if len(numbers) > 5 else "")


def read_evals(
    path: Path, warn: Callable[[str], None] | None = None
) -> dict[tuple[str, int], dict[str, float]]:
    """(family, env_steps) -> metrics: success, return and optimality, and those of `EXTRA` the
    file has. A resumed run may have evaluated a step twice (after its last checkpoint, then
    again after the resume); the later row wins. A row cut short or unreadable (a run stopped
    while writing it) is skipped, and so is a value that is not finite (that value alone); each
    is told through ``warn`` (default: a ``warning: ...`` line on stderr). A file that cannot
    be read or lacks a needed column raises ValueError naming the file (and the columns)."""
    warn = warn or _stderr
    path = Path(path)
    rows: dict[tuple[str, int], dict[str, float]] = {}
    malformed, non_finite = [], []
    try:
        with path.open(newline="") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames or []
            missing = [c for c in REQUIRED if c not in header]
            if missing:
                has = f"its columns: {', '.join(header)}" if header else "it is empty"
                raise ValueError(
                    f"{path} has no column{'s' * (len(missing) > 1)} {', '.join(missing)} "
                    f"({has}); an evals.csv as fdo train writes it has {', '.join(REQUIRED)}"
                )
            wanted = [c for c in (*METRICS, *EXTRA) if c in header]
            for row in reader:
                try:
                    if None in row or not row["family"]:  # more fields than the header
                        raise ValueError
                    key = (row["family"], int(row["env_steps"]))
                    values = {c: float(row[c]) for c in wanted}
                except (TypeError, ValueError):
                    malformed.append(reader.line_num)
                    continue
                bad = [c for c, v in values.items() if not math.isfinite(v)]
                if bad:
                    non_finite.append(reader.line_num)
                rows[key] = {c: v for c, v in values.items() if c not in bad}
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ValueError(f"cannot read {path}: {getattr(err, 'strerror', None) or err}") from None
    if malformed:
        warn(f"warning: {path}: skipped {len(malformed)} malformed row(s) ({_lines(malformed)})")
    if non_finite:
        warn(
            f"warning: {path}: skipped the values that are not finite (NaN, inf) in "
            f"{len(non_finite)} row(s) ({_lines(non_finite)})"
        )
    return rows


def exact_optimum(world: str) -> bool:
    """Whether ``world`` has an exact optimum to score the steps against (the grids' BFS). A
    Navigation world (continuous, ``ROBOT_SPECS``) has only the yardstick's lower bound: its
    "optimality" is bound / steps. A name that is no known world counts as a grid."""
    from fdo.envs.registry import ROBOT_SPECS, resolve_env_id

    try:
        return resolve_env_id(world) not in ROBOT_SPECS
    except ValueError:
        return True


Runs = dict[tuple[str, str], dict[int, dict]]
"""(world, variant) -> seed -> that run's evaluations (`read_evals`)."""
Configs = dict[tuple[str, str], list[dict]]
"""(world, variant) -> the config.json of each of its runs that has one."""


def _config(run: Path) -> dict:
    """A run's config.json, or {} where it has none (or one that cannot be read)."""
    try:
        data = json.loads((Path(run) / "config.json").read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def load_grid(run_dir: Path, configs: Configs | None = None, warn=None) -> Runs:
    """(world, variant) -> seed -> that run's evaluations, of an experiment folder
    (``RUN_DIR/<world>/<variant>/seed<k>/evals.csv``); ``configs``, if given, gets each run's
    config.json."""
    runs: Runs = defaultdict(dict)
    for path in sorted(Path(run_dir).glob("*/*/seed*/evals.csv")):
        seed_dir = path.parent
        seed = seed_dir.name.removeprefix("seed")
        if not seed.isdigit():
            continue
        key = (seed_dir.parent.parent.name, seed_dir.parent.name)
        runs[key][int(seed)] = read_evals(path, warn)
        if configs is not None and (config := _config(seed_dir)):
            configs.setdefault(key, []).append(config)
    if not runs:
        raise FileNotFoundError(f"no <world>/<variant>/seed<k>/evals.csv under {run_dir}")
    return dict(runs)


def is_run(folder: Path) -> bool:
    """Whether ``folder`` is one ``fdo train`` run (it holds an evals.csv)."""
    return (Path(folder) / "evals.csv").is_file()


def load_dirs(folders: list[Path], configs: Configs | None = None, warn=None) -> Runs:
    """The runs of ``fdo train`` run folders and ``fdo experiment`` grids, together. A train
    run is a curve of its own, on the world of its config.json, labelled by its method; where
    two runs on one world share a method, by the method and the folder's name (or path)."""
    runs: Runs = {}
    singles: list[tuple[Path, dict]] = []
    for folder in dict.fromkeys(Path(f) for f in folders):  # each folder once, in order
        if is_run(folder):
            singles.append((folder, _config(folder)))
        elif folder.is_dir() and any(folder.glob("*/*/seed*/evals.csv")):
            found: Configs = {}
            for key, per_seed in load_grid(folder, found, warn).items():
                runs.setdefault(key, {}).update(per_seed)
                if configs is not None:
                    configs.setdefault(key, []).extend(found.get(key, []))
        elif not folder.exists():
            raise FileNotFoundError(f"{folder}: no such folder")
        else:
            raise FileNotFoundError(
                f"{folder} holds neither an evals.csv (a fdo train run) nor "
                "<world>/<variant>/seed<k>/evals.csv (a fdo experiment grid)"
            )
    for (folder, config), label in zip(singles, _labels(singles, set(runs))):
        key = (_world(config), label)
        runs[key] = {int(config.get("seed", 0)): read_evals(folder / "evals.csv", warn)}
        if configs is not None and config:
            configs[key] = [config]
    return runs


def _world(config: dict) -> str:
    return str(config.get("env", "unknown world"))


def _labels(singles: list[tuple[Path, dict]], taken: set) -> list[str]:
    """The legend names of train runs: the method, else the method and the folder's name,
    else the method and its path: the first that tells every run (of a world) apart."""
    for name in (
        lambda f, c: c.get("method", f.name),
        lambda f, c: f"{c.get('method', '?')} ({f.name})",
        lambda f, c: f"{c.get('method', '?')} ({f})",
    ):
        labels = [name(f, c) for f, c in singles]
        keys = [(_world(c), label) for (_, c), label in zip(singles, labels)]
        if len(set(keys)) == len(keys) and not set(keys) & taken:
            return labels
    return labels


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


def mean_ci_over_seeds(x: np.ndarray) -> str:
    """A table cell: the mean of one value per seed ± the 95% Student-t half-width."""
    if len(x) == 0:
        return "–"
    if len(x) == 1:
        return f"{x[0]:.3f}"
    half = t975(len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return f"{x.mean():.3f} ± {half:.3f}"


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
