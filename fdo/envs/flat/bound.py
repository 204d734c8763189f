"""A lower bound on the steps FlatWorld needs to meet a subgoal sequence from a start.

A subgoal is met where its colours hold: a colour holds inside any of its circles, several
colours inside the intersection of one circle of each. The distance from a point to such an
intersection is at least its distance to each circle, and the distance between two intersections
at least the gap between any circle of one and any circle of the other (zero where they overlap;
circles that do not pairwise overlap meet nowhere); a tour of the subgoals in order is at least
the sum of those gaps, minimised over the circles chosen for each subgoal (a shortest path over
the sequence). One step moves `STEP`, so the bound is that length over `STEP`, rounded up, and
at least one step. It is a bound, not the optimum: the optimum's path may bend around circles
the task avoids, and an intersection may lie farther than its circles' gaps say.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence

import numpy as np

from fdo.envs.flat.world import CIRCLES, STEP

Option = str | Iterable[str]
"""One way to meet a subgoal: a colour, or several colours that all hold."""


def _regions(option: Option) -> list[tuple[int, ...]]:
    """The circle sets (one circle per colour) whose intersection meets ``option``."""
    names = (option,) if isinstance(option, str) else tuple(sorted(set(option)))
    per = [[i for i, c in enumerate(CIRCLES) if c[0] == n] for n in names]
    if any(not p for p in per):
        return []
    out = []
    for combo in itertools.product(*per):
        circles = tuple(sorted(set(combo)))
        if all(_overlap(i, j) for i, j in itertools.combinations(circles, 2)):
            out.append(circles)  # circles apart meet nowhere
    return out


def _overlap(i: int, j: int) -> bool:
    """Whether the open disks ``i`` and ``j`` share a point."""
    _, xi, yi, ri = CIRCLES[i]
    _, xj, yj, rj = CIRCLES[j]
    return math.hypot(xi - xj, yi - yj) < ri + rj


def _gap(i: int, j: int) -> float:
    _, xi, yi, ri = CIRCLES[i]
    _, xj, yj, rj = CIRCLES[j]
    return max(0.0, math.hypot(xi - xj, yi - yj) - ri - rj)


def _to_circle(xy: np.ndarray, i: int) -> float:
    _, x, y, r = CIRCLES[i]
    return max(0.0, math.hypot(float(xy[0]) - x, float(xy[1]) - y) - r)


def tour_length(start: np.ndarray, sequence: Sequence[Sequence[Option]]) -> float | None:
    """The bound's length of a tour from ``start`` through ``sequence`` (each subgoal a list of
    options, any of which meets it); None if some subgoal names no circle."""
    layers = [[r for opt in subgoal for r in _regions(opt)] for subgoal in sequence]
    if any(not layer for layer in layers):
        return None
    cost = [max(_to_circle(start, i) for i in r) for r in layers[0]] if layers else [0.0]
    for prev, layer in zip(layers, layers[1:]):
        cost = [
            min(c + max(_gap(i, j) for i in a for j in b) for c, a in zip(cost, prev))
            for b in layer
        ]
    return min(cost)


def step_lower_bound(
    start: np.ndarray, sequences: Sequence[Sequence[Sequence[Option]]]
) -> int | None:
    """The fewest steps any trace from ``start`` can take to meet one of ``sequences`` in order
    (module docstring), None if none can be met; 0 for an empty sequence."""
    best = None
    for sequence in sequences:
        if not sequence:
            return 0
        length = tour_length(np.asarray(start, dtype=np.float64), sequence)
        if length is not None:
            steps = max(1, math.ceil(length / STEP - 1e-9))
            best = steps if best is None else min(best, steps)
    return best


__all__ = ["step_lower_bound", "tour_length"]
