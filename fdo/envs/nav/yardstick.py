"""A yardstick for continuous worlds, where no exact optimum exists: a lower bound on the steps.

A task's subgoal sequence is met, at best, by a path from the robot's start that enters a zone
of the first subgoal's colours, then one of the second's, and so on. The shortest such path
through given discs, in order, is the convex "touring discs" problem

    minimise  sum_i |p_i - p_{i-1}|   over  p_i in disc i,  p_0 = the start,

and it is solved here with a certificate. The primal is relaxed one point at a time (each
``p_i`` moved to the best point of its disc given its neighbours: on the segment between them
if it crosses the disc, else on the circle, found by a refined angular search), which gives a
feasible path, an upper bound. Its segment directions ``lam_i = unit(p_i - p_{i-1})`` are a
feasible point of the Lagrange dual, whose value

    -lam_1 . p_0 + sum_i (c_i . w_i - r_i |w_i|),   w_i = lam_i - lam_{i+1},  lam_{n+1} = 0

is a lower bound on every path through the discs (weak duality: it only needs
``|lam_i| <= 1``), and equals the optimum at the optimum. The bound reported is that dual
value (with the trivial bound ``sum of gaps between consecutive discs``, whichever is larger),
so it is a provable lower bound whatever the primal's accuracy; tests check that the gap to
the primal is below 1e-6 m on known layouts.

Steps: the robot moves at most ``top_speed * dt`` per env step (the Point: 1.5 m/s, its motor
force over its damping, so 0.03 m per step, in free space; the Car: 1.2 m/s, above the largest
per-step speed measured, see `robots.CAR`), so a task needs at least
``ceil(length / (top_speed * dt))`` steps, and at least one. Avoidance constraints are
ignored (a relaxation), so the bound holds for any task whose every satisfying trace visits one
of the given subgoal sequences in order.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Collection, Sequence

import numpy as np

from fdo.envs.nav.layout import NavLayout
from fdo.envs.nav.robots import ROBOTS, Robot

Subgoal = str | int | Collection[str | int]


def touring_bounds(
    start: Sequence[float],
    centres: np.ndarray,
    radius: float,
    sweeps: int = 200,
    points: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shortest paths from ``start`` through discs ``centres (K, n, 2)`` of ``radius``, in order,
    for ``K`` disc sequences at once: ``(lower (K,), upper (K,), points (K, n, 2))``. The sweeps
    start from ``points`` (a feasible path of an earlier call), else from the centres."""
    C = np.asarray(centres, dtype=np.float64)
    K, n = C.shape[:2]
    p0 = np.broadcast_to(np.asarray(start, dtype=np.float64), (K, 2))
    if n == 0:
        return np.zeros(K), np.zeros(K), C.copy()
    P = C.copy() if points is None else np.array(points, dtype=np.float64)
    for sweep in range(sweeps):
        for i in range(n):
            a = p0 if i == 0 else P[:, i - 1]
            if i == n - 1:
                P[:, i] = _project(a, C[:, i], radius)
            else:
                P[:, i] = _best_between(a, P[:, i + 1], C[:, i], radius)
        if sweep % 4 == 3 or sweep == sweeps - 1:
            lower, upper = _certificate(p0, C, radius, P)
            if (upper - lower).max() < 1e-9:
                break
    return lower, upper, P


def _certificate(
    p0: np.ndarray, C: np.ndarray, radius: float, P: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds from the feasible path ``P``: its length, and the dual value of its
    segment directions (at least the trivial bound)."""
    K = C.shape[0]
    prev = np.concatenate([p0[:, None], P[:, :-1]], axis=1)
    seg = P - prev
    length = np.hypot(seg[..., 0], seg[..., 1])
    upper = length.sum(axis=1)
    lam = np.where(length[..., None] > 1e-12, seg / np.maximum(length, 1e-300)[..., None], 0.0)
    w = lam - np.concatenate([lam[:, 1:], np.zeros((K, 1, 2))], axis=1)
    dual = -(lam[:, 0] * p0).sum(-1) + ((C * w).sum(-1) - radius * np.hypot(*w.T).T).sum(1)
    gap_first = np.hypot(*(C[:, 0] - p0).T) - radius
    gaps = np.hypot(*(C[:, 1:] - C[:, :-1]).transpose(2, 0, 1)) - 2 * radius
    trivial = np.maximum(gap_first, 0.0) + np.maximum(gaps, 0.0).sum(axis=1)
    lower = np.maximum(np.maximum(dual, trivial), 0.0)
    return np.minimum(lower, upper), upper


def step_lower_bound(
    layout: NavLayout,
    sequences: Sequence[Sequence[Subgoal]],
    propositions: Sequence[str] | None = None,
    robot: str | Robot = "point",
) -> int | None:
    """A lower bound on the env steps any trace needs to meet one of ``sequences`` in order.

    Each sequence is a list of subgoals; a subgoal is a colour (a name in ``propositions`` or
    an index) or a set of colours (any zone of any of them will do). The bound is the best over
    the sequences and over the zones of each subgoal's colours of the touring length
    (`touring_bounds`) divided by the robot's top distance per step, rounded up; None when no
    sequence can be met (a colour without zones).
    """
    spec = ROBOTS[robot] if isinstance(robot, str) else robot
    per_step = spec.top_speed * spec.dt
    zones = layout.zone_array()
    combos: set[tuple[int, ...]] = set()
    for sequence in sequences:
        options = [_zones_of(layout, _colour_set(g, propositions)) for g in sequence]
        if any(not o for o in options):
            continue
        if not options:
            return 0
        combos |= {_drop_repeats(c) for c in itertools.product(*options)}
    if not combos:
        return None
    by_length: dict[int, list[tuple[int, ...]]] = {}
    for combo in sorted(combos):
        by_length.setdefault(len(combo), []).append(combo)
    groups = [zones[np.array(g)] for g in by_length.values()]
    # A few sweeps of every zone sequence first: a sequence whose (valid) lower bound already
    # exceeds the shortest feasible path found cannot be the best, so only the others are
    # refined to convergence. The bound stays a lower bound: a pruned sequence's optimum is
    # above the best path, whose own sequence is kept.
    rough = [touring_bounds(layout.robot, g, layout.radius, sweeps=_ROUGH_SWEEPS) for g in groups]
    shortest = min(float(upper.min()) for _, upper, _ in rough)
    best = math.inf
    for g, (lower, _, path) in zip(groups, rough):
        keep = lower <= shortest
        if keep.any():  # the refinement goes on from the rough paths
            refined, _, _ = touring_bounds(layout.robot, g[keep], layout.radius, points=path[keep])
            best = min(best, float(refined.min()))
    return max(1, math.ceil(best / per_step - 1e-9))


_ROUGH_SWEEPS = 8
"""Sweeps of every zone sequence before the ones that cannot be the shortest are dropped."""


def _colour_set(subgoal: Subgoal, propositions: Sequence[str] | None) -> set[int]:
    items = [subgoal] if isinstance(subgoal, (str, int)) else list(subgoal)
    out = set()
    for item in items:
        if isinstance(item, str):
            if propositions is None or item not in propositions:
                raise ValueError(f"unknown colour {item!r}; propositions {propositions}")
            out.add(list(propositions).index(item))
        else:
            out.add(int(item))
    return out


def _zones_of(layout: NavLayout, colours: set[int]) -> list[int]:
    return [z for z, c in enumerate(layout.colours) if c in colours]


def _drop_repeats(combo: tuple[int, ...]) -> tuple[int, ...]:
    """The same zone twice in a row costs nothing: keep it once."""
    return tuple(z for i, z in enumerate(combo) if i == 0 or z != combo[i - 1])


def _project(a: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    d = a - c
    dist = np.hypot(d[:, 0], d[:, 1])
    scale = np.where(dist > r, r / np.maximum(dist, 1e-300), 1.0)
    return c + d * scale[:, None]


def _best_between(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """``argmin |p - a| + |p - b|`` over the disc ``(c, r)``, for ``K`` triples at once."""
    ab = b - a
    t = ((c - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300)
    near = a + np.clip(t, 0.0, 1.0)[:, None] * ab  # the segment's point nearest the centre
    crosses = np.hypot(*(near - c).T) <= r
    # Otherwise on the circle, between the directions towards a and towards b.
    ta = np.arctan2(*(a - c).T[::-1])
    tb = np.arctan2(*(b - c).T[::-1])
    span = (tb - ta + np.pi) % (2 * np.pi) - np.pi
    lo, hi = np.zeros_like(ta), np.ones_like(ta)
    for _ in range(6):  # a 33-point grid, refined around its best point
        s = np.linspace(lo, hi, 33, axis=1)
        theta = ta[:, None] + span[:, None] * s
        pts = c[:, None] + r * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        cost = np.hypot(*(pts - a[:, None]).transpose(2, 0, 1))
        cost += np.hypot(*(pts - b[:, None]).transpose(2, 0, 1))
        k = cost.argmin(axis=1)
        step = (hi - lo) / 32
        mid = s[np.arange(len(k)), k]
        lo, hi = np.maximum(mid - step, 0.0), np.minimum(mid + step, 1.0)
    on_circle = pts[np.arange(len(k)), k]
    return np.where(crosses[:, None], near, on_circle)
