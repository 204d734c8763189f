"""The exact optimum on a layout: the one solver behind every exact number in fdo.

A fixed layout is a deterministic MDP, ``next_state (S, A)``. Every exact quantity is a
fewest-steps count in the product of that MDP with an automaton that reads the state entered by
each action (the start state's own label is no event): node ``q`` moves to ``advance(q, t)`` on
entering state ``t``, or dies (-1). `product_layers` is the breadth-first search of that
product,

    layer(k + 1) = {(t, advance(q, t)) : (s, q) in layer(k), t = next_state[s, a]} - seen,

one NumPy step per layer for a whole batch of independent searches, each node discovered by its
first parent in (parent, action) order, so that walking the parents back gives the
lexicographically first optimal action sequence. Its faces:

* `optimal_steps`, the yardstick of every optimality number: one search whose automaton is the
  task formula's progressions (docs/envs.md, "The optimum: `fdo.envs.grid.oracle`").
  The formula is progressed on every step, empty steps included, so ``!a U b`` is checked
  exactly.
* `entry_steps`: a search from every state with the node "has moved", ``E[s, t]``, the fewest
  steps (at least one) from ``s`` until it enters ``t``. On it, `sequence_steps` and
  `sequence_through` solve the subgoal recursion ``R_n = 0``,
  ``R_i(s) = min_{t in M_i} E[s, t] + R_{i+1}(t)`` (``M_i``: the states where subgoal ``i`` is
  reached; the exact values of Figure 10), and `myopic_steps` reaches each subgoal of a
  sequence by its own shortest path, ignoring the ones after it (best case over ties): the
  yardstick of the paper's motivating examples.

`discounted_return` is the return of finishing in ``n`` steps, as the critics are trained:
``-c`` per step, ``R_F`` on the last; `sequence_return` the same of step-count arrays.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from fdo.envs.grid.core import BatchedGridWorld, TabularModel
from fdo.logic import (
    FALSE,
    TRUE,
    AnyOf,
    Formula,
    Literal,
    LiteralLike,
    Reach,
    Task,
    advance,
    is_open,
    parse_task,
    progress,
)

# ---------------------------------------------------------- the search


#: ``advance(q, t) -> q'``: the automaton node after entering state ``t`` from node ``q``
#: (arrays of equal length), -1 where the path dies.
Advance = Callable[[np.ndarray, np.ndarray], np.ndarray]


class Layer(NamedTuple):
    """The product nodes first reached at one depth, in discovery order: search ``b``, world
    state ``s``, automaton node ``q``; ``parent`` indexes the previous layer (or the starts),
    ``action`` is the action taken there."""

    b: np.ndarray
    s: np.ndarray
    q: np.ndarray
    parent: np.ndarray
    action: np.ndarray


def product_layers(
    next_state: np.ndarray, starts: np.ndarray, advance: Advance, limit: int | None = None
) -> Iterator[Layer]:
    """Breadth-first search of the product of ``next_state`` with an automaton (see the
    module's docstring), one search per start state ``starts[b]``, each from automaton node 0:
    yields layer 1, 2, ... (at most ``limit``) until no new node is reached. A node is never
    reached twice within a search, its start included."""
    S, A = next_state.shape
    s = np.asarray(starts, dtype=np.int64)
    q = np.zeros(len(s), np.int64)
    row = np.arange(len(s)) * S  # search b's states are rows b * S + s of `seen`
    width = 4  # room for this many automaton nodes, widened as they appear
    seen = np.zeros(len(s) * S * width, dtype=bool)
    seen[(row + s) * width + q] = True
    depth = 0
    while len(s) and (limit is None or depth < limit):
        depth += 1
        # layer(k + 1): successors (t, advance(q, t)) in (parent, action) order, less `seen`
        t = next_state[s].reshape(-1)
        qq = advance(np.repeat(q, A), t)
        if qq.max(initial=-1) >= width:  # the automaton grew: widen `seen`
            grown = 2 * int(qq.max()) + 1
            seen = np.pad(seen.reshape(-1, width), ((0, 0), (0, grown - width))).reshape(-1)
            width = grown
        rr = np.repeat(row, A)
        key = (rr + t) * width + qq  # >= -1; read but never kept where the path died
        fresh = np.flatnonzero((qq >= 0) & ~seen[key])
        first = fresh[np.sort(np.unique(key[fresh], return_index=True)[1])]
        seen[key[first]] = True
        s, q, row = t[first], qq[first], rr[first]
        yield Layer(row // S, s, q, first // A, first % A)


def layer_path(layers: Sequence[Layer], index: int) -> tuple[list[int], list[int]]:
    """``(actions, states)`` from the start to node ``index`` of the last of ``layers`` (the
    layers of one search, from the first); ``states`` begins with the start's successor."""
    actions, states = [], []
    for layer in reversed(layers):
        actions.append(int(layer.action[index]))
        states.append(int(layer.s[index]))
        index = int(layer.parent[index])
    return actions[::-1], states[::-1]


# ---------------------------------------------------------- tasks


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
    """Text is parsed (``ltl:`` marks LTL); a bare literal (a subgoal from `decompose`) becomes
    "reach it"."""
    if isinstance(formula, str):
        return parse_task(formula)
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
    search = product_layers(model.next_state, [model.start], _Progressions(model, formula), limit)
    layers = []
    for layer in search:
        layers.append(layer)
        done = np.flatnonzero(layer.q == _Progressions.DONE)
        if done.size:
            actions, states = layer_path(layers, int(done[0]))
            return OracleResult(len(actions), actions, [model.start, *states])
    return OracleResult(None)


def _symbols(model: TabularModel) -> dict[int, frozenset[str]]:
    """``L(s)`` of each label index (-1: no letter)."""
    return {-1: frozenset()} | {i: frozenset((p,)) for i, p in enumerate(model.propositions)}


class _Progressions:
    """The task's automaton for `product_layers`, built as the search reaches it: a node is a
    progression of the task (node 0 the task itself, `DONE` true), ``advance(q, t)`` its
    progression on the label of state ``t``, -1 where that is false."""

    DONE = 1
    _UNKNOWN = -2

    def __init__(self, model: TabularModel, formula: Formula):
        self.column = model.label.astype(np.int64) + 1  # label -1 (none) is column 0
        self.symbols = _symbols(model)
        self.formulas: list[Formula] = [formula, TRUE]
        self.ids: dict[Formula, int] = {formula: 0, TRUE: self.DONE, FALSE: -1}
        self.table = np.full((2, len(model.propositions) + 1), self._UNKNOWN, dtype=np.int64)
        self.table[self.DONE] = self.DONE

    def __call__(self, q: np.ndarray, t: np.ndarray) -> np.ndarray:
        col = self.column[t]
        out = self.table[q, col]
        missing = out == self._UNKNOWN
        if missing.any():
            for f, c in set(zip(q[missing].tolist(), col[missing].tolist(), strict=True)):
                self.table[f, c] = self._id(progress(self.formulas[f], self.symbols[c - 1]))
            out = self.table[q, col]
        return out

    def _id(self, formula: Formula) -> int:
        known = self.ids.get(formula)
        if known is not None:
            return known
        self.ids[formula] = len(self.formulas)
        self.formulas.append(formula)
        if len(self.formulas) > len(self.table):  # room for twice as many nodes
            self.table = np.vstack([self.table, np.full_like(self.table, self._UNKNOWN)])
        return len(self.formulas) - 1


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
    None if some subgoal cannot be reached within ``limit`` steps in total. A subgoal is reached
    on entering one of its states other than the one the agent stands on."""
    goals = [_as_formula(g) for g in subgoals]
    symbols = _symbols(model)
    matches = [
        np.isin(model.label, [lab for lab in symbols if progress(g, symbols[lab]) == TRUE])
        for g in goals
    ]
    entry = entry_steps(model.next_state)
    states = np.arange(model.num_states)

    def best(start: int, goal: int, budget: int) -> int | None:
        if goal == len(goals):
            return 0
        targets = np.flatnonzero(matches[goal] & (states != start))
        dist = entry[start, targets]
        if not dist.size or not dist.min() <= budget:
            return None
        depth = int(dist.min())
        rests = [best(int(t), goal + 1, budget - depth) for t in targets[dist == depth]]
        rests = [r for r in rests if r is not None]
        return depth + min(rests) if rests else None

    return best(model.start, 0, limit)


# ---------------------------------------------------------- subgoal sequences


def _moved(q: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.ones_like(q)


def entry_steps(next_state: np.ndarray) -> np.ndarray:
    """``E (S, S)``: the fewest steps (at least one) from state ``s`` until it enters state
    ``t``; inf if never. One search per state, the automaton node 0 at the start, 1 after any
    step (so that ``E[s, s]`` is the shortest way back)."""
    S = len(next_state)
    out = np.full((S, S), np.inf)
    for depth, layer in enumerate(product_layers(next_state, np.arange(S), _moved), 1):
        out[layer.b, layer.s] = depth
    return out


def sequence_steps(
    next_state: np.ndarray, matches: Sequence[np.ndarray], entry: np.ndarray | None = None
) -> np.ndarray:
    """``(S,)``: the fewest steps from every state that reach the subgoals in order
    (``matches[i]``: the states where subgoal ``i`` is reached, each on a step of its own);
    inf if impossible, 0 for no subgoals. ``entry``: `entry_steps` of ``next_state``, if known."""
    entry = entry_steps(next_state) if entry is None else entry
    rest = np.zeros(len(next_state))
    for match in reversed(matches):  # R_i(s) = min_{t in M_i} E[s, t] + R_{i+1}(t)
        cells = np.flatnonzero(match)
        if not cells.size:
            return np.full(len(next_state), np.inf)
        rest = (entry[:, cells] + rest[cells]).min(axis=1)
    return rest


def sequence_through(
    next_state: np.ndarray, matches: Sequence[np.ndarray], entry: np.ndarray | None = None
) -> np.ndarray:
    """``(S, S)``: the fewest steps from state ``s`` that reach the subgoals in order when
    subgoal 0 is reached on entering state ``t``, ``E[s, t] + R_1(t)``; inf where ``t`` does
    not reach subgoal 0 or the rest cannot follow. The minimum over ``t`` is `sequence_steps`."""
    entry = entry_steps(next_state) if entry is None else entry
    rest = sequence_steps(next_state, matches[1:], entry)
    out = np.full(entry.shape, np.inf)
    cells = np.flatnonzero(np.asarray(matches[0], dtype=bool) & np.isfinite(rest))
    out[:, cells] = entry[:, cells] + rest[cells]
    return out


def discounted_return(steps, gamma: float, step_cost: float, reward_final: float):
    """The return of finishing in ``n = steps`` steps, ``-c`` on each and ``R_F`` on the last:
    ``sum_{j<n} -c gamma^j + gamma^(n-1) R_F = -c (1 - gamma^n) / (1 - gamma) + gamma^(n-1) R_F``.
    Plain arithmetic, so ``steps`` may be a number, a NumPy array or a torch tensor."""
    disc = (1 - gamma**steps) / (1 - gamma) if gamma < 1 else steps
    return -step_cost * disc + gamma ** (steps - 1) * reward_final


def sequence_return(steps, gamma: float, step_cost: float, reward_final: float) -> np.ndarray:
    """`discounted_return` of step counts as an array, NaN where a count is inf (impossible)."""
    steps = np.asarray(steps, dtype=float)
    finite = np.isfinite(steps)
    value = discounted_return(np.where(finite, steps, 1.0), gamma, step_cost, reward_final)
    return np.where(finite, value, np.nan)


# ---------------------------------------------------------- tasks that never end


def optimal_visits(model: TabularModel, task: Task | str, horizon: int) -> int:
    """The most accepting visits any action sequence of ``horizon`` steps from ``model.start``
    collects on ``task`` (any task of the task protocol; for an infinite-horizon task its
    rounds, `fdo.logic.ltl.buchi`), counted as the planner counts them: the exact yardstick of
    an infinite task's visits. A step that rejects the task ends the episode.

    Dynamic programming over the product of the layout's MDP with the task's states reachable
    from the start, ``V_t(s, q) = max_a [visit(q, s') + V_{t+1}(s', q')]``, ``V_horizon = 0``,
    one NumPy step per time step for all product nodes."""
    if isinstance(task, str):
        task = parse_task(task, model.propositions)
    symbols = _symbols(model)
    S, A = model.next_state.shape
    ids: dict[tuple[int, Task], int] = {(model.start, task): 0}
    nodes: list[tuple[int, Task]] = [(model.start, task)]
    succ: list[list[int]] = []
    gain: list[list[int]] = []
    i = 0
    memo: dict[tuple[Task, int], tuple[Task, bool]] = {}
    while i < len(nodes):
        s, q = nodes[i]
        row, rew = [], []
        for a in range(A):
            t = int(model.next_state[s, a])
            key = (q, int(model.label[t]))
            if key not in memo:
                memo[key] = advance(q, symbols[key[1]])
            q2, visit = memo[key]
            if not is_open(q2):
                row.append(-1)  # the episode ends here (a finite task: done, with its visit)
                rew.append(int(visit))
                continue
            nid = ids.get((t, q2))
            if nid is None:
                nid = ids[(t, q2)] = len(nodes)
                nodes.append((t, q2))
            row.append(nid)
            rew.append(int(visit))
        succ.append(row)
        gain.append(rew)
        i += 1
    nxt = np.array(succ, dtype=np.int64)
    r = np.array(gain, dtype=np.int64)
    value = np.zeros(len(nodes) + 1, dtype=np.int64)  # the last entry: an ended episode
    nxt = np.where(nxt < 0, len(nodes), nxt)
    for _ in range(int(horizon)):
        value = np.append((r + value[nxt]).max(1), 0)
    return int(value[0])
