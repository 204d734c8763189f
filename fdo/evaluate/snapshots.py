"""Learning curves from a run's snapshots (Figures 8 and 11, DeepLTL's five tasks over a run):
every ``agent-<N>.pt`` that ``fdo train --snapshot-every N`` kept, evaluated zero-shot on a set
of tasks with the planner stored with it.

``fdo experiment curve --runs LABEL=RUN ... --tasks SET --out DIR`` runs it and draws
``curve.png`` (`fdo.viz.curves.plot_snapshot_curves`). A row per (run, snapshot): its env
steps, the run's wall-clock at that step (from ``progress.csv``, where the run has one), and
per task the success and the mean steps of the successful episodes. Rows of earlier
``curve.csv`` files and a run's own evaluations while training (``evals.csv``) join the same
table, so a curve stopped part-way is not evaluated twice.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

SNAPSHOT = re.compile(r"agent-(\d+)\.pt")


def snapshots(run: Path, every: int = 0) -> list[tuple[int, Path]]:
    """The run's snapshots as (env steps, path), oldest first; with ``every`` only those at a
    multiple of it. ``ValueError`` if there are none."""
    found = ((SNAPSHOT.fullmatch(p.name), p) for p in (Path(run) / "snapshots").glob("*"))
    out = sorted((int(m.group(1)), p) for m, p in found if m)
    out = [(n, p) for n, p in out if not every or n % every == 0]
    if not out:
        at = f" at a multiple of {every}" if every else ""
        raise ValueError(
            f"no snapshots/agent-<N>.pt{at} in {run} "
            "(a run keeps them with fdo train --snapshot-every N)"
        )
    return out


def wall_clock(run: Path) -> Callable[[int], float] | None:
    """The run's training seconds at a number of env steps (``progress.csv``, interpolated;
    a resumed run's clock starts again at each resume, so its segments are added up); None if
    the run kept no progress file."""
    path = Path(run) / "progress.csv"
    if not path.is_file():
        return None
    with open(path, newline="") as f:
        rows = [(int(r["env_steps"]), float(r["seconds"])) for r in csv.DictReader(f)]
    if not rows:
        return None
    total, offset, last = [], 0.0, 0.0
    for _, t in rows:
        if t < last:  # a resume: the clock started again
            offset += last
        total.append(offset + t)
        last = t
    steps = np.array([n for n, _ in rows], dtype=float)
    seconds = np.array(total)
    return lambda n: round(float(np.interp(n, steps, seconds)), 1)


def snapshot_curve(
    runs: Mapping[str, Path],
    tasks: Mapping[str, str],
    evaluate_snapshot: Callable[[Path, str], list],
    every: int = 0,
    report: Callable[[dict], None] = lambda row: None,
) -> list[dict]:
    """Rows of the curve of every run (label -> run folder): each snapshot evaluated on every
    task by ``evaluate_snapshot(path, task text)`` (its episode records). Every run's snapshots
    are listed before the first is evaluated, so a run without any is refused at once."""
    listed = {label: snapshots(run, every) for label, run in runs.items()}
    rows = []
    for label, snaps in listed.items():
        clock = wall_clock(runs[label])
        for steps, path in snaps:
            row: dict = {"run": label, "env_steps": steps}
            if clock is not None:
                row["seconds"] = clock(steps)
            for name, text in tasks.items():
                records = evaluate_snapshot(path, text)
                won = [r.steps for r in records if r.success]
                row[name] = round(float(np.mean([r.success for r in records])), 3)
                row[name + "-steps"] = round(float(np.mean(won)), 1) if won else ""
            rows.append(row)
            report(row)
    return rows


def read_curve(path: Path, tasks: Mapping[str, str]) -> list[dict]:
    """The rows of an earlier ``curve.csv`` (the columns of ``tasks`` as numbers)."""
    types = {"run": str, "env_steps": int} | {name: float for name in tasks}
    return [{k: r[k] for k in types} for r in _read_csv(path, types)]


def read_evals(label: str, path: Path, tasks: Mapping[str, str]) -> list[dict]:
    """A run's own evaluations while training (its ``evals.csv``, read by
    `fdo.viz.evals.read_evals`), as curve rows: the steps at which every family of ``tasks`` was
    evaluated."""
    from fdo.viz.evals import read_evals as read_run_evals

    by_steps: dict[int, dict] = {}
    for (family, steps), metrics in sorted(read_run_evals(Path(path)).items()):
        if family in tasks:
            row = by_steps.setdefault(steps, {"run": label, "env_steps": steps})
            row[family] = metrics["success"]
    found = [r for _, r in sorted(by_steps.items()) if all(n in r for n in tasks)]
    if not found:
        raise ValueError(f"{path}: no evaluation of all of {', '.join(tasks)}")
    return found


def write_curve(rows: list[dict], path: Path) -> None:
    """``curve.csv``: a row per snapshot, the columns of every row."""
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, restval="")
        w.writeheader()
        w.writerows(rows)


def first_solved(rows: list[dict], tasks: Mapping[str, str], level: float = 0.95) -> dict | None:
    """The first row (of the first run) at which every task reaches success ``level``."""
    return next((r for r in rows if all(float(r[n]) >= level for n in tasks)), None)


def _read_csv(path: Path, types: dict) -> list[dict]:
    """A CSV file's rows, the columns of ``types`` converted; ``ValueError`` naming the file."""
    if not Path(path).is_file():
        raise ValueError(f"{path}: no such file")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = sorted(set(types) - set(reader.fieldnames or ()))
        if missing:
            raise ValueError(f"{path}: no column {', '.join(missing)}")
        try:
            return [r | {k: tp(r[k]) for k, tp in types.items()} for r in reader]
        except (TypeError, ValueError) as err:
            raise ValueError(f"{path}, line {reader.line_num}: {err}") from None


__all__ = [
    "first_solved",
    "read_curve",
    "read_evals",
    "snapshot_curve",
    "snapshots",
    "wall_clock",
    "write_curve",
]
