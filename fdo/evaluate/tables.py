"""A results table: a set of tasks over several evaluation seeds, every episode on file, and a
``summary.md`` a person reads, with the peers' published numbers beside ours.

``fdo eval --tasks SET --seeds 1001-1003 --out DIR`` runs it (the headline tables of
docs/benchmarks.md come from it). A row per task:

* finite tasks: success (mean ± 95% CI over every episode of every seed), the mean steps of the
  successful episodes (as the peers count them) beside their optimum (the grids' exact one) or
  lower bound (a continuous world's), optimality (optimum or bound over steps, 0 for a failure),
  each seed's success and the outcomes (successes / falsified / time-outs);
* tasks that never end: accepting visits (mean ± CI, each seed's), the violation rate and, on
  the grids, the exact maximum and visits over it.

A file already in the folder that was written with the same settings is read, not run again:
an interrupted table resumes, and one split over processes (a seed each, into one folder) is
joined by running the whole command once more.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fdo.evaluate.peers import peers_of_task
from fdo.evaluate.records import EpisodeRecord, load_records, mean_ci, write_records


@dataclass
class TaskRow:
    """One task's episodes over the seeds of a table."""

    name: str
    text: str
    records: list[EpisodeRecord] = field(default_factory=list)
    per_seed: list[float] = field(default_factory=list)
    """Each seed's success (a finite task) or accepting visits (one that never ends)."""
    seconds: float = 0.0
    """Wall-clock of the episodes run here (files read again are not timed)."""
    steps_run: int = 0
    """Env steps of the episodes run here."""

    @property
    def infinite(self) -> bool:
        return bool(self.records) and all(r.infinite for r in self.records)


def table_tasks(spec: str) -> dict[str, str]:
    """The tasks of a table, file name -> task: a named set's members (``deepltl-zones-1``, ...),
    families and sets joined by commas (``dnf,recursive``: one row each, named so), one family
    (its name), or one formula (``task``)."""
    from fdo.logic import TASK_SETS, is_family

    parts = [p.strip() for p in spec.split(",")]
    if len(parts) > 1 and not all(p and is_family(p) for p in parts):
        parts = [spec]  # a formula with a comma in it is one task
    out: dict[str, str] = {}
    for part in parts:
        if part in TASK_SETS:
            out.update({f"{part}-{k}": t for k, t in enumerate(TASK_SETS[part], 1)})
        elif is_family(part):
            out[part.replace(":", "-")] = part
        else:
            out["task"] = part
    return out


def _same_run(a: dict | None, b: dict) -> bool:
    """Two files' settings describe one evaluation (the fdo version that wrote them aside)."""
    if a is None:
        return False
    return {k: v for k, v in a.items() if k != "fdo"} == {k: v for k, v in b.items() if k != "fdo"}


def _reused(path: Path, settings: dict) -> list[EpisodeRecord] | None:
    """The episodes of ``path`` if it was written with ``settings``; else None (run again)."""
    if not path.is_file():
        return None
    try:
        saved, episodes = load_records(path)
        if not _same_run(saved, settings):
            return None
        return [EpisodeRecord.from_json(e) for e in episodes]
    except (ValueError, TypeError) as err:
        told = str(err) if str(path) in str(err) else f"{path}: {err}"
        raise ValueError(f"{told}; delete it to evaluate again") from None


def run_table(
    evaluate_one: Callable[[str, int], list[EpisodeRecord]],
    settings_of: Callable[[str, int], dict],
    tasks: Mapping[str, str],
    seeds: Sequence[int],
    out: Path,
    report: Callable[[str], None] = lambda line: None,
) -> list[TaskRow]:
    """Every task of ``tasks`` (file name -> task text) on every seed: ``evaluate_one(text,
    seed)`` gives its episodes, written to ``out/<name>-<seed>.json`` with ``settings_of(text,
    seed)`` (``fdo eval --json`` files: ``fdo solve --replay`` runs any of them again); a file
    there with the same settings is read instead."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, text in tasks.items():
        row = TaskRow(name, text)
        for seed in seeds:
            path, settings = out / f"{name}-{seed}.json", settings_of(text, seed)
            records = _reused(path, settings)
            again = records is not None
            if not again:
                t0 = time.perf_counter()
                records = evaluate_one(text, seed)
                row.seconds += time.perf_counter() - t0
                row.steps_run += sum(r.steps for r in records)
                write_records(path, settings, records)
            row.records += records
            infinite = bool(records) and all(r.infinite for r in records)
            score = [r.visits if infinite else r.success for r in records]
            row.per_seed.append(float(np.mean(score)) if score else float("nan"))
            what = "visits" if infinite else "success"
            read = " (read from its file)" if again else ""
            report(f"{name} seed {seed}: {what} {row.per_seed[-1]:.3f}{read}")
        rows.append(row)
    return rows


def summary_markdown(title: str, command: str, rows: Sequence[TaskRow], exact: bool) -> str:
    """The table of ``rows`` as markdown: what was run (``command``), how each number is made,
    a row per task, the peers' columns where they published the task."""
    finite = [r for r in rows if not r.infinite]
    infinite = [r for r in rows if r.infinite]
    lines = [f"# {title}", "", f"Command: `{command}`.", ""]
    if finite:
        lines += _finite(finite, exact) + [""]
    if infinite:
        lines += _infinite(infinite, exact) + [""]
    seconds, steps = sum(r.seconds for r in rows), sum(r.steps_run for r in rows)
    if steps:
        lines += [
            f"Planner and world: {1e3 * seconds / steps:.3f} ms per env step "
            f"({steps:,} steps evaluated here, {seconds:.0f} s).",
            "",
        ]
    return "\n".join(lines)


def _peer_columns(rows: Sequence[TaskRow]) -> tuple[str, ...]:
    names: tuple[str, ...] = ()
    for r in rows:
        found = peers_of_task(r.text)
        if found and len(found[0]) > len(names):
            names = found[0]
    return names


def _peer_cells(row: TaskRow, names: tuple[str, ...]) -> list[str]:
    found = peers_of_task(row.text)
    if not found:
        return ["–"] * len(names)
    return [found[1][found[0].index(n)] if n in found[0] else "–" for n in names]


def _task_cell(text: str) -> str:
    return "`" + text.removeprefix("ltl:").replace("|", "\\|") + "`"


def _finite(rows: Sequence[TaskRow], exact: bool) -> list[str]:
    peers = _peer_columns(rows)
    yard = "optimal steps" if exact else "lower bound"
    lines = [
        "Success and optimality: mean ± 95% CI over all episodes; steps: the mean over the "
        f"successful ones (as the peers count them), beside their {yard}"
        + ("" if exact else " (a bound, not the optimum: optimality is an upper bound)")
        + "; per seed: each seed's success. The peers: success / mean steps of successful "
        "episodes, as published. Outcomes: successes / falsified (something to avoid was met, "
        "or a bounded world left) / time-outs.",
        "",
    ]
    cols = ["task", "success", "steps", yard, "optimality", "per seed", "outcomes", *peers]
    lines += ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    for r in rows:
        won = [x for x in r.records if x.success]
        success = mean_ci(np.array([x.success for x in r.records], dtype=float))
        steps = np.mean([x.steps for x in won]) if won else float("nan")
        bound = [x.optimal_steps for x in won if x.optimal_steps is not None]
        opt = mean_ci(np.array([x.optimality for x in r.records], dtype=float))
        cells = [
            _task_cell(r.text),
            f"{success[0]:.3f} ± {success[1]:.3f}",
            f"{steps:.1f}",
            f"{np.mean(bound):.1f}" if bound else "–",
            f"{opt[0]:.3f} ± {opt[1]:.3f}",
            " / ".join(f"{s:.3f}" for s in r.per_seed),
            _outcomes(r.records),
            *_peer_cells(r, peers),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _outcomes(records: Sequence[EpisodeRecord]) -> str:
    n = Counter(x.outcome for x in records)
    return f"{n['success']} / {n['falsified']} / {n['timeout']}"


def _infinite(rows: Sequence[TaskRow], exact: bool) -> list[str]:
    peers = _peer_columns(rows)
    lines = [
        "Accepting visits: mean ± 95% CI over all episodes of a task (each runs to the world's "
        "horizon, ending early only on a violation); violation rate: episodes that made the "
        "task unsatisfiable (or left a bounded world) before the horizon; per seed: each "
        "seed's visits. The peers: mean ± s.d. over their seeds, as published.",
        "",
    ]
    cols = ["task", "accepting visits", "per seed", "violation rate"]
    cols += ["exact maximum", "visits / maximum"] if exact else []
    cols += list(peers)
    lines += ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    for r in rows:
        visits = mean_ci(np.array([x.visits for x in r.records], dtype=float))
        violated = float(np.mean([not x.success for x in r.records]))
        cells = [
            _task_cell(r.text),
            f"{visits[0]:.2f} ± {visits[1]:.2f}",
            " / ".join(f"{s:.2f}" for s in r.per_seed),
            f"{violated:.3f}",
        ]
        if exact:
            most = float(np.mean([x.max_visits for x in r.records]))
            ratio = mean_ci(np.array([x.optimality for x in r.records], dtype=float))
            cells += [f"{most:.2f}", f"{ratio[0]:.3f} ± {ratio[1]:.3f}"]
        lines.append("| " + " | ".join(cells + _peer_cells(r, peers)) + " |")
    return lines


__all__ = ["TaskRow", "run_table", "summary_markdown", "table_tasks"]
