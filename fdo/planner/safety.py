"""Unsafe-symbol avoidance (Algorithm 2, line 8): actions whose value of *reaching* an unsafe
symbol q is high, Q_q(s, a; empty) >= kappa, come "too close" to q and are masked.

Calibration of kappa. With -c per step, R_F on reaching q and discount gamma, an exact critic of
the option "reach q" is worth R_F - c for an action that enters q at once, and
-c + gamma (R_F - c) for one that needs two steps. kappa is the midpoint of the two, so an action
is masked iff the critic believes it steps onto q right away: the tightest mask that still forbids
every violation (Letter, 7x7: 0.99 vs 0.9701, kappa = 0.980). A learned critic blurs that gap, so
`calibrate_kappa` fits kappa to the trained critic on random layouts (best F1 at predicting "this
action enters q"); training stores the fitted value with the agent, and the planner uses it.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache
from itertools import combinations

import numpy as np
import torch

from fdo.logic import (
    Conjunction,
    Literal,
    Task,
    advance,
    falsifying,
    is_open,
    is_rejected,
    subgoal_names,
    subgoal_of,
)


def avoided_symbols(formula: Task, propositions: Iterable[str], setbacks: bool = True) -> set[str]:
    """The symbols the low level must not step on (any task of the task protocol).

    The paper's unsafe set (Algorithm 2, line 12) is ``{q : prog({q}, phi) = false}``. Exact
    progression often keeps a fallback branch, so a violation does not falsify the task but
    *sets it back*: in ``(!e U a) | (d ; (!e U a))`` (after reaching ``d``) entering ``e`` leaves
    ``d ; (!e U a)``, the task is never falsified, and an agent that walks through ``e`` loops
    between ``d`` and ``e`` forever. With ``setbacks`` (default), a symbol after which the
    shortest accepting sequence gets longer is avoided as well; ``setbacks=False`` is the paper's
    set exactly. On an infinite task a setback is a symbol after which the next accepting
    visit is more subgoals away (``G F (e & (!a U f))`` after ``e``: ``a``).
    """
    propositions = tuple(propositions)
    unsafe = falsifying(formula, propositions)
    if not setbacks:
        return set(unsafe)
    now = formula.distance()
    setback = set()
    for q in propositions:
        after, visit = advance(formula, (q,))
        if q not in unsafe and not visit and is_open(after) and after.distance() > now:
            setback.add(q)
    return set(unsafe) | setback


def label_sets(space) -> tuple[frozenset[str], ...] | None:
    """The non-empty labels a world of ``space`` can show, if it may hold several propositions
    at once (its agent has assignments: each proposition alone and every assignment); None in a
    world of one proposition per step."""
    if not getattr(space, "m", 0):
        return None
    singles = [frozenset((p,)) for p in space.propositions]
    return tuple(singles + [frozenset(a) for a in space.assignments])


def avoided_subgoals(formula: Task, space, setbacks: bool = True) -> list[Literal | Conjunction]:
    """The subgoals whose reaching the low level must prevent, as subgoals of ``space`` (the
    shield asks their options' critics, Q_g(s, a; empty)).

    In a world of one proposition per step: the literals of `avoided_symbols`. Where a step may
    hold several (docs/logic.md, "Several propositions at once"), every label the world can show
    (`label_sets`) is judged by itself (it falsifies the task, or sets it back); a bad label is
    avoided through the smallest part of it that every possible label holding it is bad for
    (``green`` when every label with green is; ``blue & green`` when ``blue`` alone is fine). A
    bad label with no such part is avoided as itself, more than it needs: ``red`` in ``F
    (orange & (!red U magenta))`` after orange, though ``{red, magenta}`` would do (left
    alone, an agent walks orange, red, orange, red... until the time-out); the planner lets
    the plan's own subgoal through (`exempt`)."""
    sets = label_sets(space)
    if sets is None:
        names = avoided_symbols(formula, space.propositions, setbacks)
        return [Literal(q) for q in sorted(names)]
    now = label_distance(formula, sets)
    bad = set()
    for label in sets:
        after, visit = advance(formula, label)
        if is_rejected(after):
            bad.add(label)
        elif setbacks and not visit and label_distance(after, sets) > now:
            bad.add(label)
    out: set[frozenset[str]] = set()
    for label in bad:
        part = next(
            (
                frozenset(c)
                for size in range(1, len(label) + 1)
                for c in combinations(sorted(label), size)
                if (len(c) == 1 or space.knows(subgoal_of(c)))
                and all(t in bad for t in sets if frozenset(c) <= t)
            ),
            None,
        )
        out.add(label if part is None else part)
    kept = [a for a in out if not any(b < a for b in out)]  # covered by a smaller one
    return sorted((subgoal_of(a) for a in kept), key=str)


@lru_cache(maxsize=1 << 14)
def label_distance(task: Task, sets: tuple[frozenset[str], ...], limit: int = 12) -> int:
    """The fewest steps of the world's labels ``sets`` (each step one of them, an empty step
    free) from ``task`` to its next accepting visit: the task's own `distance` counts events
    the world never shows (``{orange, magenta}`` in FlatWorld), so a setback is judged by
    this one. ``limit`` if none is found that near (or the task is no longer open)."""
    frontier, seen = {task}, {task}
    for d in range(limit):
        nxt = set()
        for t in frontier:
            if not is_open(t):
                continue
            for label in sets:
                after, visit = advance(t, label)
                if visit or not is_open(after) and not is_rejected(after):
                    return d + 1
                if is_open(after) and after not in seen:
                    seen.add(after)
                    nxt.add(after)
        if not nxt:
            break
        frontier = nxt
    return limit


def exempt(avoid: list, subgoal) -> list:
    """``avoid`` less what reaching ``subgoal`` (the plan's next) reaches by itself (it, or a
    part of a conjunction it needs), so that the shield does not forbid the plan's own goal."""
    if getattr(subgoal, "negated", False):
        return avoid
    need = subgoal_names(subgoal)
    return [a for a in avoid if not subgoal_names(a) <= need]


def default_kappa(gamma: float, step_cost: float, reward_final: float) -> float:
    one = reward_final - step_cost
    two = -step_cost + gamma * one
    return 0.5 * (one + two)


def safe_actions(unsafe_q: np.ndarray, kappa: float) -> tuple[np.ndarray, np.ndarray]:
    """From Q_q(s, a; empty) of shape (n_unsafe, A): (allowed mask (A,), fallback scores (A,)).

    If every action is masked the planner takes the least dangerous one, the action whose
    highest unsafe value is lowest (defined fallback; the paper leaves this case open).
    """
    if unsafe_q.shape[0] == 0:
        return np.ones(unsafe_q.shape[1], dtype=bool), np.zeros(unsafe_q.shape[1])
    danger = unsafe_q.max(0)
    return danger < kappa, danger


@torch.no_grad()
def calibrate_kappa(
    agent, env_id: str, layouts: int = 40, seed: int = 7, recall: float | None = None
) -> tuple[float, float, float]:
    """Empirical kappa: the threshold at which ``Q_q(s, a; empty) >= kappa`` best predicts
    "action a enters q" (highest F1) on random layouts, judged against the world's own
    transition table (a grid), or on states a world without one samples with the labels after
    each action (``one_step``: FlatWorld, 200 per layout). Returns (kappa, precision, recall).
    ``recall``: instead of the best F1, the highest kappa that masks at least that share of
    the entering actions (default: the world's ``shield_recall``, else the best F1).

    The analytic midpoint (`default_kappa`) assumes an exact critic; a learned one blurs the
    one-step / two-step gap by a few hundredths (measured:
    benchmarks/diagnostics/bench_planner.py), so the threshold is fitted to the critic it serves
    and stored with the agent.
    """
    from fdo.envs import make_batch

    world = make_batch(env_id, layouts)
    world.reset(seed=seed)
    values, truth = [], []
    if hasattr(world, "tabular"):  # the grids: every free cell, against the transition table
        batches = []
        for b in range(layouts):
            model = world.tabular(b)
            states = np.flatnonzero(model.label < 0)
            after = model.label[model.next_state[states]]  # (S, A) label index after each action
            batches.append((model.observe(states), lambda q, after=after: after == q))
    else:  # a world that samples states and the label masks after each action (FlatWorld)
        obs, masks = world.one_step(200 * layouts, np.random.default_rng(seed))
        batches = [(obs, lambda q: (masks >> q) & 1 == 1)]
    for obs, enters in batches:
        for q in range(agent.space.k):
            seq = np.full((len(obs), 2), agent.space.pad)
            seq[:, 0] = q
            values.append(agent.q_values(obs, seq).cpu().numpy())
            truth.append(enters(q))
    v, t = np.concatenate(values).ravel(), np.concatenate(truth).ravel()
    recall = getattr(world, "shield_recall", None) if recall is None else recall
    if recall is not None:
        k = float(np.quantile(v[t], 1.0 - recall))
        pred = v >= k
        tp = (pred & t).sum()
        return k, float(tp / max(1, pred.sum())), float(tp / max(1, t.sum()))
    best = (
        default_kappa(agent.config.gamma, agent.config.step_cost, agent.config.reward_final),
        0.0,
        0.0,
        -1.0,
    )
    for k in np.quantile(v[t], np.linspace(0.0, 1.0, 101)):
        pred = v >= k
        tp, fp, fn = (pred & t).sum(), (pred & ~t).sum(), (~pred & t).sum()
        f1 = 2 * tp / max(1, 2 * tp + fp + fn)
        if f1 > best[3]:
            best = (float(k), tp / max(1, tp + fp), tp / max(1, tp + fn), f1)
    return best[0], float(best[1]), float(best[2])
