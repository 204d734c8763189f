"""The exact optimum of a task on a layout: the yardstick for every optimality number.

`optimal_steps` is a breadth-first search over (world state, progressed formula) pairs, as
semantics.md ("Rewards and the optimum") defines it. The trace event of step ``t`` is the label
of the state entered by action ``t``; the start state's own label is not an event. The formula
is progressed on every step, empty steps included, so ``!a U b`` is checked exactly.

`myopic_steps` is the yardstick of the paper's motivating examples: reach each subgoal of a
sequence by its own shortest path, ignoring the subgoals after it (best case over ties).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from fdo.envs.core import BatchedGridWorld, TabularModel
from fdo.logic import FALSE, TRUE, AnyOf, Formula, Literal, LiteralLike, Reach, parse, progress


@dataclass(frozen=True)
class OracleResult:
    """``steps``: the fewest steps that progress the task to true, None if impossible within
    the limit. ``actions``: one optimal action sequence; ``states``: the states it visits,
    the start first (``len(states) == len(actions) + 1``; both empty when unsolvable)."""

    steps: int | None
    actions: list[int] = field(default_factory=list)
    states: list[int] = field(default_factory=list)

    @property
    def solved(self) -> bool:
        return self.steps is not None


def _as_formula(formula: Formula | LiteralLike | str) -> Formula:
    """Text is parsed; a bare literal (a subgoal from `decompose`) becomes "reach it"."""
    if isinstance(formula, str):
        return parse(formula)
    if isinstance(formula, Literal | AnyOf):
        return Reach(formula)
    return formula


def optimal_steps(model: TabularModel, formula: Formula | str, limit: int) -> OracleResult:
    """Fewest steps from ``model.start`` that make ``formula`` true, searching ``limit`` deep."""
    formula = _as_formula(formula)
    if formula == TRUE:
        return OracleResult(0, [], [model.start])
    if formula == FALSE:
        return OracleResult(None)
    nxt = model.next_state.tolist()
    label = model.label.tolist()
    symbols = {-1: frozenset()} | {i: frozenset((p,)) for i, p in enumerate(model.propositions)}
    # Formulas are interned to ints: 0 is FALSE, 1 is TRUE, 2 the task.
    ids: dict[Formula, int] = {FALSE: 0, TRUE: 1, formula: 2}
    formulas: list[Formula] = [FALSE, TRUE, formula]
    step_memo: dict[tuple[int, int], int] = {}
    start = (model.start, 2)
    parent: dict[tuple[int, int], tuple[tuple[int, int], int] | None] = {start: None}
    frontier = [start]
    for _ in range(limit):
        new_frontier = []
        for node in frontier:
            s, f = node
            for a, t in enumerate(nxt[s]):
                lab = label[t]
                g = step_memo.get((f, lab))
                if g is None:
                    h = progress(formulas[f], symbols[lab])
                    if h not in ids:
                        ids[h] = len(formulas)
                        formulas.append(h)
                    g = step_memo[(f, lab)] = ids[h]
                if g == 0:
                    continue
                child = (t, g)
                if child in parent:
                    continue
                parent[child] = (node, a)
                if g == 1:
                    return _path(parent, child)
                new_frontier.append(child)
        if not new_frontier:
            break
        frontier = new_frontier
    return OracleResult(None)


def _path(parent: dict, node: tuple[int, int]) -> OracleResult:
    actions, states = [], [node[0]]
    while parent[node] is not None:
        node, a = parent[node]
        actions.append(a)
        states.append(node[0])
    return OracleResult(len(actions), actions[::-1], states[::-1])


def optimal_steps_batch(
    world: BatchedGridWorld, formulas: Sequence[Formula | str], limit: int | None = None
) -> list[OracleResult]:
    """`optimal_steps` of ``formulas[b]`` in env ``b`` of ``world`` from its current state;
    ``limit`` defaults to the world's ``max_episode_steps``."""
    if len(formulas) != world.num_envs:
        raise ValueError(f"got {len(formulas)} formulas for {world.num_envs} envs")
    limit = world.max_episode_steps if limit is None else limit
    return [optimal_steps(world.tabular(b), f, limit) for b, f in enumerate(formulas)]


def myopic_steps(model: TabularModel, subgoals: Sequence[Formula | str], limit: int) -> int | None:
    """Steps taken by reaching each subgoal (a literal task such as ``"wood"``) in turn by a
    shortest path that ignores the later ones; among equally near targets, the best choice.
    None if some subgoal cannot be reached within ``limit`` steps in total."""
    goals = [_as_formula(g) for g in subgoals]
    nxt = model.next_state.tolist()
    label = model.label.tolist()
    symbols = {-1: frozenset()} | {i: frozenset((p,)) for i, p in enumerate(model.propositions)}
    reached = [{lab for lab in symbols if progress(g, symbols[lab]) == TRUE} for g in goals]

    def nearest(start: int, goal: int, budget: int) -> tuple[int, list[int]] | None:
        seen, frontier = {start}, [start]
        for depth in range(1, budget + 1):
            frontier = [t for s in frontier for t in nxt[s] if t not in seen and not seen.add(t)]
            hits = sorted({t for t in frontier if label[t] in reached[goal]})
            if hits:
                return depth, hits
            if not frontier:
                return None
        return None

    def best(start: int, goal: int, budget: int) -> int | None:
        if goal == len(goals):
            return 0
        found = nearest(start, goal, budget)
        if found is None:
            return None
        depth, hits = found
        rests = [best(t, goal + 1, budget - depth) for t in hits]
        rests = [r for r in rests if r is not None]
        return depth + min(rests) if rests else None

    return best(model.start, 0, limit)
