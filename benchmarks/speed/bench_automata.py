"""Automaton sizes and build times: DeepLTL's five LetterWorld tasks, and draws of LTL2Action's
two families.

    python benchmarks/speed/bench_automata.py [--n 500] [--seed 0]

Per task: the automaton's states, the time to build it (parse and Spot, every cache emptied
first) and to enumerate its subgoal sequences; per family the median / 95th percentile / maximum
over ``--n`` draws.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fdo.logic import DEEPLTL_LETTER, clear_caches, family_sampler, parse_task
from fdo.logic.ltl.automaton import _build

PROPS = tuple("abcdefghijkl")
FAMILIES = ("ltl2action-eventually", "ltl2action-until")


def timed(make) -> tuple[int, float, int, float]:
    """(states, build seconds, subgoal sequences, their enumeration's seconds) of ``make()``."""
    clear_caches()
    _build.cache_clear()
    t0 = time.perf_counter()
    task = make()
    built = time.perf_counter() - t0
    t0 = time.perf_counter()
    n = len(task.sequences())
    return task.automaton.n_states, built, n, time.perf_counter() - t0


def main(n: int, seed: int) -> None:
    if n < 1:
        raise ValueError(f"--n must be at least 1, got {n}")
    print("| task | states | build (ms) | subgoal sequences | their enumeration (ms) |")
    print("| --- | --- | --- | --- | --- |")
    for i, text in enumerate(DEEPLTL_LETTER, 1):
        states, built, count, enum = timed(lambda text=text: parse_task("ltl:" + text, PROPS))
        print(f"| deepltl-{i} | {states} | {built * 1e3:.1f} | {count} | {enum * 1e3:.1f} |")

    def spread(values, scale: float, fmt: str) -> str:
        return " / ".join(format(v * scale, fmt) for v in np.percentile(values, [50, 95, 100]))

    for family in FAMILIES:
        rng, draw = np.random.default_rng(seed), family_sampler(family)
        rows = np.array([timed(lambda d=draw, r=rng: d(r, PROPS)) for _ in range(n)])
        print(
            f"| {family} ({n} draws; median / p95 / max) | {spread(rows[:, 0], 1, '.0f')} "
            f"| {spread(rows[:, 1], 1e3, '.1f')} | {spread(rows[:, 2], 1, '.0f')} "
            f"| {spread(rows[:, 3], 1e3, '.1f')} |"
        )


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=500, help="draws of each family")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    run(main, args.n, args.seed)
