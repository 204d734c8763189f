"""A co-safe LTL task as a minimal deterministic automaton, built by progression in pure Python.

Construction (`to_automaton`):

1. The formula in negation normal form (`fdo.logic.ltl.syntax.nnf`) over ``& | X U R``.
2. States are *progressions*: the obligation that the rest of the trace must meet, as a monotone
   Boolean function of the formula's temporal sub-formulas and literals (its "atoms"), kept in
   the one canonical form such a function has: the antichain of its minimal terms (a DNF in
   which no term contains another, and none holds ``a`` and ``!a`` together). Progression
   through an event ``σ`` (the set of propositions true at a step) is the usual rewriting

       prog(a) = [a ∈ σ]    prog(X φ) = φ
       prog(φ U ψ) = prog(ψ) ∨ (prog(φ) ∧ φ U ψ)
       prog(φ R ψ) = prog(ψ) ∧ (prog(φ) ∨ φ R ψ)

   and the states reachable from the formula are explored breadth first over every event. Atoms
   are sub-formulas, so there are finitely many states; more than `MAX_STATES` is refused, and so
   is a construction past its work budget (`fdo.logic.ltl.progress`, which holds the algebra).
3. Acceptance is semantic, not syntactic: a state is *accepting* when every continuation reaches
   the state ``true`` (no path from it avoids ``true`` forever: a good prefix has been read, so
   ``X (a | !a)`` is accepting before any step), *rejecting* when ``true`` cannot be reached.
4. Moore's partition refinement merges states with the same future, so the automaton is minimal
   for the task "read a good prefix".

The task is *co-safe* when some finite trace is a good prefix; a formula whose initial state is
rejecting (``G a``, ``G F a``, ``F G a``, ``F a & G !b``) is refused. For the syntactically
co-safe fragment (negation on atoms, only ``X F U``, ``&``, ``|``), acceptance is exactly "a
good prefix has been read". Safety obligations (``G R W``) are met by reaching ``true``, which
is exact too except for tautologies that no step decides (``G a | F !a`` is accepted at the
first step without ``a`` rather than at once).

Events: worlds whose steps hold at most one proposition (the grid and zone worlds) build with
``single_event=True`` (the default): the alphabet is "no proposition" plus one event per
mentioned proposition; a proposition the formula does not mention is the empty event. With
``single_event=False`` every subset of the mentioned propositions is an event.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from itertools import product

import numpy as np

from fdo.logic.ltl.dfa import _acceptance, _explore, _minimise
from fdo.logic.ltl.events import MAX_SUBSET_PROPS, EventIndex, alphabet, vocabulary_of
from fdo.logic.ltl.progress import (
    MAX_WORK,
    _Budget,
    _dnf,
    _show_dnf,
)
from fdo.logic.ltl.syntax import LTL, atoms, nnf, parse_ltl
from fdo.logic.ttl.conjunction import subgoal_of
from fdo.logic.ttl.formula import FALSE, TRUE, FormulaError, Literal

MAX_STATES = 4096
"""The most states (before minimisation) an automaton may have; a bigger one is refused."""
MAX_SEQUENCES = 512
"""The most subgoal sequences one automaton state hands the planner."""
MAX_INCLUSION_STATES = 600
"""Language inclusion between states (`Automaton.included`) is computed up to this size."""
PLAN_HORIZON = 8
"""Subgoal sequences handed to the planner stop after this many subgoals (it re-plans after
each one, so a long task is planned over its next steps)."""
# ----------------------------------------------------------------- the automaton


class NotCoSafe(FormulaError):
    """The formula has no good prefix: no finite trace satisfies it for good."""


@dataclass(frozen=True)
class ReachAvoid:
    """One step of a reach-avoid sequence: reach any proposition of ``reach`` (it moves the
    automaton to the next state of the path) while avoiding every one of ``avoid`` (it would
    move it elsewhere than the path's next state or back to this one). ``empty`` says what a
    step with no proposition does: ``"stay"``, ``"reach"`` (it advances by itself) or
    ``"avoid"`` (it leaves the path, e.g. while ``a`` must hold in ``a U b``). Propositions
    range over the automaton's vocabulary; one it does not mention acts as an empty step."""

    reach: frozenset[str]
    avoid: frozenset[str]
    empty: str = "stay"
    sets: tuple[frozenset[str], ...] = ()
    """Where a step may hold several propositions (``single_event=False``): the sets of two or
    more that reach the next state while none of their non-empty subsets does (``red &
    magenta`` in ``F (red & magenta)``), each a subgoal beside those of ``reach``."""

    def __str__(self) -> str:
        options = sorted(self.reach) + [" & ".join(sorted(s)) for s in self.sets]
        reach = "|".join(options) or ("∅" if self.empty == "reach" else "-")
        avoid = f" avoid {'|'.join(sorted(self.avoid))}" if self.avoid else ""
        return f"reach {reach}{avoid}"


@dataclass(eq=False)
class Automaton(EventIndex):
    """A minimal deterministic automaton of a co-safe task (module docstring): states
    ``0 .. n_states - 1``, `initial`, `step`, `accepting`, `rejecting`."""

    formula: LTL
    vocabulary: tuple[str, ...]
    single_event: bool
    events: tuple[frozenset[str], ...]
    delta: np.ndarray  # (n_states, n_events) next state
    accept: np.ndarray  # (n_states,) bool
    reject: np.ndarray  # (n_states,) bool
    residuals: tuple[str, ...]  # each state's remaining obligation, as text
    initial: int = 0
    mentioned: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        self.index_events()
        self._distance = self._distances()
        self._edges: dict[tuple[int, int], ReachAvoid] = {}
        self._inclusion: np.ndarray | None = None

    def __repr__(self) -> str:
        return f"Automaton({str(self.formula)!r}, {self.n_states} states)"

    @property
    def n_states(self) -> int:
        return len(self.delta)

    def step(self, state: int, true_props) -> int:
        return int(self.delta[state, self.event(true_props)])

    def accepting(self, state: int) -> bool:
        """A good prefix has been read: every continuation satisfies the task."""
        return bool(self.accept[state])

    def rejecting(self, state: int) -> bool:
        """No continuation can satisfy the task any more."""
        return bool(self.reject[state])

    def event_of(self, prop: str | None) -> int:
        """The event of a step on which only ``prop`` holds (None: no proposition)."""
        return self._index[frozenset((prop,)) & frozenset(self.mentioned)]

    # ------------------------------------------------------------ paths to acceptance
    def _distances(self) -> np.ndarray:
        """Fewest non-empty events from each state to acceptance (empty steps are free; a
        large number where acceptance is unreachable): Bellman-Ford, all states at once."""
        far = np.iinfo(np.int64).max // 4
        dist = np.where(self.accept, 0, far).astype(np.int64)
        cost = np.ones(len(self.events), dtype=np.int64)
        cost[self._index[frozenset()]] = 0
        while True:
            new = np.minimum(dist, (dist[self.delta] + cost).min(1))
            if (new == dist).all():
                return dist
            dist = new

    def included(self, p: int, q: int) -> bool:
        """Whether every continuation accepted from state ``p`` is accepted from ``q``
        (language inclusion; False for automata over `MAX_INCLUSION_STATES` states, which are
        not checked)."""
        if self._inclusion is None:
            self._inclusion = self._inclusions()
        return bool(self._inclusion[p, q]) if self._inclusion.size else False

    def _inclusions(self) -> np.ndarray:
        """``incl[p, q]``: L(p) ⊆ L(q), as the complement of the least fixpoint "some word
        leads p to acceptance and q not" over all pairs at once (acceptance is absorbing)."""
        n = self.n_states
        if n > MAX_INCLUSION_STATES:
            return np.zeros((0, 0), dtype=bool)
        apart = self.accept[:, None] & ~self.accept[None, :]
        while True:
            # some event leads (p, q) to a pair already apart
            more = apart | apart[self.delta[:, None, :], self.delta[None, :, :]].any(-1)
            if (more == apart).all():
                return ~apart
            apart = more

    def distance(self, state: int) -> int:
        """The fewest subgoals (non-empty events) from ``state`` to acceptance."""
        if self.reject[state]:
            raise ValueError("a rejecting state has no path to acceptance")
        return int(self._distance[state])

    def _edge(self, q: int, t: int) -> ReachAvoid:
        key = (q, t)
        if key not in self._edges:
            self._edges[key] = self._make_edge(q, t)
        return self._edges[key]

    def _make_edge(self, q: int, t: int) -> ReachAvoid:
        props = self.vocabulary
        where = {p: int(self.delta[q, self.event_of(p)]) for p in props}
        empty_to = int(self.delta[q, self.event_of(None)])
        empty = "reach" if empty_to == t else "stay" if empty_to == q else "avoid"
        reach = frozenset(p for p in props if where[p] == t)
        sets: list[frozenset[str]] = []
        if not self.single_event:
            to_t = [e for e in self.events if len(e) and int(self.delta[q, self._index[e]]) == t]
            sets = [
                e for e in to_t if len(e) > 1 and not any(f < e for f in to_t) and not e & reach
            ]
        return ReachAvoid(
            reach,
            frozenset(p for p in props if where[p] not in (q, t)),
            empty,
            tuple(sorted(sets, key=lambda e: (len(e), sorted(e)))),
        )

    def reach_avoid(
        self,
        state: int,
        limit: int = 256,
        horizon: int | None = None,
        forward_only: bool = False,
    ) -> list[tuple[ReachAvoid, ...]]:
        """The reach-avoid sequences from ``state``: one per simple path to acceptance (no state
        twice, none rejecting), fewest subgoals first, at most ``limit``; empty for an
        accepting or a rejecting state. ``horizon``: a path is cut after that many subgoals
        (steps an empty step does not take), so a long task gives its first steps, as a
        receding-horizon planner wants them. ``forward_only``: no step to a state farther from
        acceptance (`distance`) than the one it leaves (a setback), nor to one whose every
        accepted continuation the state it leaves accepts too (`included`): such a subgoal is a
        detour that no plan needs (after ``b`` in ``!a U (b & (!c U d))`` reaching ``a`` only
        drops the option of a second ``b``)."""
        if self.accept[state] or self.reject[state]:
            return []
        empty = self._index[frozenset()]
        out: list[tuple[ReachAvoid, ...]] = []
        frontier: list[tuple[tuple[int, ...], int]] = [((state,), 0)]  # (path, its subgoals)
        expanded = 0
        while frontier and len(out) < limit and expanded < 100 * limit:
            nxt = []
            for path, n in frontier:
                if expanded >= 100 * limit or len(nxt) >= 8 * limit:
                    break  # the first paths found are the shortest: enough candidates
                q = path[-1]
                expanded += 1
                for t in dict.fromkeys(int(x) for x in self.delta[q]):
                    if t in path or self.reject[t]:
                        continue
                    if forward_only and (
                        self._distance[t] > self._distance[q] or self.included(t, q)
                    ):
                        continue
                    m = n + (self.delta[q, empty] != t)
                    if self.accept[t] or (horizon is not None and m >= horizon):
                        out.append(tuple(self._edge(a, b) for a, b in zip(path, path[1:] + (t,))))
                    else:
                        nxt.append((path + (t,), m))
            nxt.sort(key=lambda pm: pm[1])
            frontier = nxt
        out.sort(key=lambda seq: sum(ra.empty != "reach" for ra in seq))
        return out[:limit]


@lru_cache(maxsize=256)
def _build(
    formula: LTL, vocabulary: tuple[str, ...], single_event: bool, budget: int = MAX_WORK
) -> Automaton:
    mentioned = sorted(atoms(formula))
    events = alphabet(mentioned, single_event)
    _Budget.reset(budget)
    states, delta = _explore(_dnf(nnf(formula)), events)
    accept, reject = _acceptance(states, delta)
    block = _minimise(delta, accept, reject)
    n = int(block.max()) + 1
    first = [int(np.flatnonzero(block == b)[0]) for b in range(n)]
    return Automaton(
        formula=formula,
        vocabulary=vocabulary,
        single_event=single_event,
        events=events,
        delta=block[delta[first]],
        accept=accept[first],
        reject=reject[first],
        residuals=tuple(_show_dnf(states[q]) for q in first),
        initial=int(block[0]),
    )


def to_automaton(
    formula: LTL | str, propositions=None, single_event: bool = True, cosafe: bool = True
) -> Automaton:
    """The minimal deterministic automaton of ``formula`` (LTL text or `LTL`) over the events
    of a world with ``propositions`` (default: the ones the formula mentions; a formula that
    mentions others raises ``ValueError``). With ``cosafe`` (default) a formula with no good
    prefix raises `FormulaError` saying why."""
    f = parse_ltl(formula) if isinstance(formula, str) else formula
    mentioned = atoms(f)
    vocabulary = vocabulary_of(mentioned, propositions)
    automaton = _build(f, vocabulary, bool(single_event))
    if cosafe and automaton.residuals[automaton.initial] == "false":
        raise FormulaError(f"{str(f)!r} can never be satisfied")
    if cosafe and automaton.rejecting(automaton.initial):
        if single_event and len(mentioned) <= MAX_SUBSET_PROPS:
            try:  # only to say why; a budget of its own, and no reason if it runs out
                together = _build(f, vocabulary, False, MAX_WORK // 4)
            except FormulaError:
                together = automaton
            if not together.rejecting(together.initial):
                raise FormulaError(
                    f"{str(f)!r} needs several propositions to hold at one step, which never "
                    "happens in a world where at most one holds at a time (single_event=True)"
                )
        raise NotCoSafe(
            f"{str(f)!r} has no good prefix: no finite trace satisfies it for good (a task that "
            "never ends: parse_task makes it an infinite-horizon task, fdo.logic.BuchiTask)"
        )
    return automaton


# ----------------------------------------------------------------- a task in progress


@dataclass(frozen=True)
class AutomatonTask:
    """An LTL task part-way done: its automaton and the state reached. It takes the place of a
    TTL formula everywhere (``fdo.logic.progress``, ``decompose``, ``depth``,
    ``unsafe_symbols``, ``propositions``); accepting and rejecting states are the constants
    ``TRUE`` and ``FALSE`` (`task_of`). ``str`` is ``ltl:`` and the formula (the remaining
    obligation once it has moved), text that `fdo.logic.parse_task` reads back."""

    automaton: Automaton
    state: int

    def __str__(self) -> str:
        a = self.automaton
        text = str(a.formula) if self.state == a.initial else a.residuals[self.state]
        return "ltl:" + text

    @property
    def mentioned(self) -> frozenset[str]:
        return frozenset(self.automaton.mentioned)

    def progressed(self, symbols):
        return task_of(self.automaton, self.automaton.step(self.state, symbols))

    # ----------------------------------------------------------- the task protocol
    infinite = False

    def status(self):
        from fdo.logic.task import Status

        return Status.OPEN  # accepting and rejecting states are TRUE and FALSE (task_of)

    def advance(self, symbols):
        after = self.progressed(symbols)
        return after, after == TRUE

    def candidates(self, width: int = 8):
        from fdo.logic.task import Candidate

        return tuple(Candidate(s) for s in self.sequences() if s)

    def falsifying(self, propositions) -> frozenset[str]:
        return frozenset(
            q for q in propositions if self.progressed(frozenset((q,)) & self.mentioned) == FALSE
        )

    def distance(self) -> int:
        return self.depth()

    def reach_avoid(self, limit: int = 256) -> list[tuple[ReachAvoid, ...]]:
        return self.automaton.reach_avoid(self.state, limit)

    def depth(self) -> int:
        return self.automaton.distance(self.state)

    def sequences(self, limit: int = MAX_SEQUENCES) -> tuple[tuple[Literal, ...], ...]:
        """The subgoal sequences of Algorithm 3 for this state: the reach-avoid sequences that
        never step back or aside (``forward_only``), cut at `PLAN_HORIZON` subgoals, with their
        reach sets split into one sequence per proposition or set of them (`ReachAvoid.sets`;
        as TTL splits a disjunction); a step
        that an empty step takes by itself is no subgoal. Shortest first, at most ``limit``."""
        return _literal_sequences(self, limit)


@lru_cache(maxsize=1 << 14)
def _literal_sequences(task: AutomatonTask, limit: int) -> tuple[tuple[Literal, ...], ...]:
    out: dict[tuple[Literal, ...], None] = {}
    paths = task.automaton.reach_avoid(task.state, horizon=PLAN_HORIZON, forward_only=True)
    for path in paths:
        steps = [
            [Literal(p) for p in sorted(ra.reach)] + [subgoal_of(e) for e in ra.sets]
            for ra in path
            if ra.empty != "reach"
        ]
        if any(not s for s in steps):
            continue
        for combo in product(*steps):
            out[tuple(combo)] = None
            if len(out) >= limit:
                return tuple(sorted(out, key=len))
    return tuple(sorted(out, key=len))


def task_of(automaton: Automaton, state: int):
    """The task at ``state``: ``TRUE`` if accepting, ``FALSE`` if rejecting, else an
    `AutomatonTask`."""
    if automaton.accept[state]:
        return TRUE
    if automaton.reject[state]:
        return FALSE
    return AutomatonTask(automaton, int(state))


__all__ = [
    "MAX_SEQUENCES",
    "MAX_STATES",
    "MAX_WORK",
    "Automaton",
    "NotCoSafe",
    "AutomatonTask",
    "ReachAvoid",
    "task_of",
    "to_automaton",
]
