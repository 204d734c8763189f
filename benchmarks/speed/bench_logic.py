"""Timing of the logic layer: progression along a long trace, and decomposition.

    python benchmarks/speed/bench_logic.py

Progression: depth-5 recursive tasks over a..e along one 1000-step random trace (an empty step
with probability 0.6, else one proposition); a task that progresses to true or false is replaced
by the next pre-sampled one, so every call has work to do. Three figures per call: *uncached*
(every memo table emptied before each call), *cold* (tables emptied once, before the pass) and
*warm* (the same pass again). Decomposition: 5-term DNF tasks, tables emptied before each call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fdo.logic import (
    FALSE,
    TRUE,
    clear_caches,
    decompose,
    progress,
    sample_dnf,
    sample_recursive,
)

PROPS = ("a", "b", "c", "d", "e")
STEPS = 1000


def _trace(rng: np.random.Generator) -> list[frozenset[str]]:
    return [
        frozenset() if rng.random() < 0.6 else frozenset({PROPS[int(rng.integers(len(PROPS)))]})
        for _ in range(STEPS)
    ]


def _progress_pass(tasks, trace, clear_each: bool) -> tuple[list[float], int]:
    """Seconds of each progress() call over the trace, and how many tasks were used."""
    index, formula, times = 0, tasks[0], []
    for step in trace:
        if clear_each:
            clear_caches()
        start = time.perf_counter()
        formula = progress(formula, step)
        times.append(time.perf_counter() - start)
        if formula in (TRUE, FALSE):
            index += 1
            formula = tasks[index]
    return times, index + 1


def _report(name: str, times: list[float]) -> None:
    mean, median, p99 = (x * 1e6 for x in (np.mean(times), *np.percentile(times, [50, 99])))
    print(f"  {name:<9}mean {mean:7.1f} us/call, median {median:7.1f} us, p99 {p99:7.1f} us")


def main() -> None:
    rng = np.random.default_rng(0)
    tasks = [sample_recursive(rng, PROPS, depth=5) for _ in range(STEPS)]
    trace = _trace(rng)

    uncached, used = _progress_pass(tasks, trace, clear_each=True)
    clear_caches()
    cold, _ = _progress_pass(tasks, trace, clear_each=False)
    warm, _ = _progress_pass(tasks, trace, clear_each=False)
    print(f"progress, depth-5 recursive tasks, {STEPS}-step trace ({used} tasks used):")
    _report("uncached", uncached)
    _report("cold", cold)
    _report("warm", warm)

    dnfs = [sample_dnf(rng, PROPS, n_terms=5) for _ in range(500)]
    times = []
    for formula in dnfs:
        clear_caches()
        start = time.perf_counter()
        decompose(formula)
        times.append(time.perf_counter() - start)
    print(f"decompose, 5-term DNF tasks ({len(dnfs)} tasks):")
    _report("cold", times)


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # --help
    run(main)
