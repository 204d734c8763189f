"""A grid's final agents on many fresh episodes: the tables of Figures 5, 7, 8, 9 and 11.

``fdo experiment final --out GRID --tasks dnf,recursive --seeds 1001-1003`` evaluates the
``agent.pt`` of every run of a grid (``GRID/<world>/<method>/seed<k>/``, `fdo experiment`'s
layout) on every task and evaluation seed, writes each run's episodes under ``RUN/final/``
(``<task>-<seed>.json``, `fdo.evaluate.tables.run_table`: a file of the same settings is read,
not run again) and ``GRID/final.md``:

* per world, task and method: success, return and optimality, each training seed's mean over
  its episodes, then the mean over training seeds ± the 95% Student-t half-width over them;
* per method after the reference: the reference minus it, **paired** episode by episode (the
  reference's training seed k against the method's seed k, on the same evaluation episodes, so
  the layouts' luck cancels), pooled over the seeds both have, ± a 95% half-width.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from fdo.evaluate.paired import METRICS, paired_differences
from fdo.evaluate.records import EpisodeRecord, mean_ci, mean_ci_over_seeds
from fdo.evaluate.tables import TaskRow, run_table

Runs = dict[tuple[str, str], dict[int, Path]]
"""(world, method) -> training seed -> run folder."""


def grid_runs(grid: Path) -> Runs:
    """The finished-enough runs of a grid: every ``<world>/<method>/seed<k>/agent.pt``."""
    grid = Path(grid)
    if not grid.is_dir():
        raise ValueError(f"{grid}: no such directory")
    runs: Runs = {}
    for agent in sorted(grid.glob("*/*/seed*/agent.pt")):
        run = agent.parent
        seed = run.name.removeprefix("seed")
        if seed.isdigit():
            runs.setdefault((run.parts[-3], run.parts[-2]), {})[int(seed)] = run
    if not runs:
        raise ValueError(f"{grid}: no <world>/<method>/seed<k>/agent.pt (a fdo experiment grid)")
    return runs


def evaluate_grid(
    runs: Runs,
    tasks: dict[str, str],
    seeds: Sequence[int],
    evaluator: Callable[[Path], tuple[Callable, Callable]],
    report: Callable[[str], None] = lambda line: None,
) -> dict[tuple[str, str, int], list[TaskRow]]:
    """Every run's rows of `run_table` (files in ``RUN/final``): ``evaluator(run)`` gives the
    run's ``(evaluate_one, settings_of)``, its agent loaded once."""
    out = {}
    for (world, method), per_seed in runs.items():
        for seed, run in sorted(per_seed.items()):
            evaluate_one, settings_of = evaluator(run)
            label = f"{world}/{method}/seed{seed}"
            out[world, method, seed] = run_table(
                evaluate_one, settings_of, tasks, seeds, run / "final",
                report=lambda line, label=label: report(f"{label} {line}"),
            )  # fmt: skip
    return out


def _values(records: list[EpisodeRecord], metric: str) -> np.ndarray:
    if metric == "return":
        return np.array([r.episode_return for r in records], dtype=float)
    return np.array([getattr(r, metric) for r in records], dtype=float)


def final_markdown(
    results: dict[tuple[str, str, int], list[TaskRow]], reference: str, command: str
) -> str:
    """The table of `evaluate_grid`'s results (see the module's docstring)."""
    worlds = list(dict.fromkeys(w for w, _, _ in results))
    methods = list(dict.fromkeys(m for _, m, _ in results))
    if reference in methods:
        methods.remove(reference)
        methods.insert(0, reference)
    lines = [
        "# Final agents",
        "",
        f"Command: `{command}`.",
        "",
        "Each training seed's mean over its episodes; the cell: mean over training seeds ± 95% "
        "Student-t half-width (per seed in brackets). Paired: the reference "
        f"({methods[0]}) minus the method, episode by episode on the same episodes, pooled "
        "over the training seeds both have, ± 95% half-width.",
        "",
        "| world | task | method | seeds | episodes per run | success | return | optimality "
        "| paired: success | paired: optimality |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for world in worlds:
        names = [r.name for r in next(v for k, v in results.items() if k[0] == world)]
        for i, name in enumerate(names):
            for method in methods:
                mine = {
                    s: rows[i] for (w, m, s), rows in results.items() if (w, m) == (world, method)
                }
                if not mine:
                    continue
                means = {
                    m: np.array([np.nanmean(_values(r.records, m)) for r in mine.values()])
                    for m in METRICS
                }
                cells = [
                    world,
                    name,
                    method,
                    str(len(mine)),
                    str(len(next(iter(mine.values())).records)),
                ]
                for m in METRICS:
                    per = ", ".join(f"{v:.3f}" for v in means[m])
                    cells.append(f"{mean_ci_over_seeds(means[m])} ({per})")
                cells += _paired(results, world, i, methods[0], method)
                lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _paired(results, world: str, task: int, reference: str, method: str) -> list[str]:
    if method == reference:
        return ["–", "–"]
    diffs: dict[str, list[np.ndarray]] = {"success": [], "optimality": []}
    for (w, m, s), rows in results.items():
        if (w, m) != (world, method) or (world, reference, s) not in results:
            continue
        ref = [r.to_json() for r in results[world, reference, s][task].records]
        mine = [r.to_json() for r in rows[task].records]
        try:
            found = paired_differences(ref, mine, tuple(diffs))
        except ValueError as err:
            raise ValueError(f"{world}/{method}/seed{s} against {reference}: {err}") from None
        for k, d in found.items():
            diffs[k].append(d)
    if not diffs["success"]:
        return ["–", "–"]
    cells = []
    for d in diffs.values():
        mean, half = mean_ci(np.nan_to_num(np.concatenate(d)))
        cells.append(f"{mean:+.3f} ± {half:.3f}")
    return cells


__all__ = ["evaluate_grid", "final_markdown", "grid_runs"]
