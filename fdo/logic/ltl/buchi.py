"""Infinite-horizon LTL tasks: a Büchi automaton from Spot, read as the task protocol.

An ``ltl:`` task with no good prefix (``G F a``, ``F G a``, ``F a & G !b``) never ends. It is
translated by Spot (``spot.translate(f, "TGBA", "deterministic")``: a transition-based
generalized Büchi automaton, deterministic whenever one exists, as for every ``G F`` / ``G``
conjunction; ``F G`` tasks come out semi-deterministic) and then read here:

1. **Rounds.** The automaton's condition is ``Inf(0) & ... & Inf(k-1)``: each of the ``k``
   acceptance marks must recur. A node of the task's graph is ``(q, M)``: Spot's state ``q``
   and the marks ``M`` met since the last completed round. A transition adds its marks to
   ``M``; when ``M`` holds all ``k`` the round is complete, the step is an **accepting visit**
   and ``M`` empties. So ``G F a & G F b`` counts one visit per round in which both ``a`` and
   ``b`` were reached, in either order; ``F G x`` (one mark, on the loop inside ``x``) one per
   step spent in ``x`` after the one entering it; a pure safety task (``k = 0``) one per step.
2. **Runs.** Nodes that cannot reach a cycle through a visit are removed, so a task is rejected
   exactly when no run is left. The task in progress is the *set* of nodes its runs are in
   (one node for a deterministic automaton), and a step is a visit when some run completes a
   round on it.
3. **Lassos.** From each node the planner gets the paths to a cycle through a visit (a prefix,
   then the cycle; `BuchiTask.candidates`). A step to another node on a proposition is a
   subgoal; a step the empty event takes is free. A cycle that is one proposition's self-loop
   is a *hold*: ``F G x`` is "reach ``x``, then stay in it".

Spot is the ``omega`` extra (``pip install 'fdo[omega]'``); finite tasks never import it. The
translation (`fdo.logic.ltl.spot`) runs in a forked child with a time limit
(`TRANSLATE_SECONDS`), so a formula whose automaton explodes is refused within seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

from fdo.logic.ltl.events import EventIndex, alphabet
from fdo.logic.ltl.spot import EXTRA, TRANSLATE_SECONDS, translate
from fdo.logic.ltl.syntax import LTL, atoms
from fdo.logic.task import Candidate, Status
from fdo.logic.ttl.conjunction import Conjunction, subgoal_of
from fdo.logic.ttl.formula import FormulaError, Literal

MAX_MARKS = 12
"""The most acceptance marks (``G F`` conjuncts, roughly) a task may need: nodes are ``2^k``."""
MAX_NODES = 8192
"""The most nodes (Spot's states times the rounds' marks) a task's graph may have."""
MAX_LASSOS = 256
"""The most lassos one node hands the planner."""
MAX_UNROLL = 16
"""An unrolled candidate holds at most this many subgoals."""


# ----------------------------------------------------------------- the task's graph


@dataclass(eq=False)
class BuchiAutomaton(EventIndex):
    """The graph of an infinite-horizon task (module docstring): nodes ``0 .. n - 1``, node
    `initial`; ``trans[p][e]`` the ``(node, visit)`` pairs event ``e`` leads ``p`` to."""

    formula: LTL
    vocabulary: tuple[str, ...]
    single_event: bool
    events: tuple[frozenset[str], ...]
    trans: tuple[tuple[tuple[tuple[int, bool], ...], ...], ...]
    names: tuple[str, ...]  # each node as "q<state>" plus the marks met this round
    marks: int
    deterministic: bool
    initial: int = 0
    mentioned: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        self.index_events()
        self._distance = self._distances()

    def __repr__(self) -> str:
        return f"BuchiAutomaton({str(self.formula)!r}, {self.n_nodes} nodes)"

    @property
    def n_nodes(self) -> int:
        return len(self.trans)

    def step(self, nodes: frozenset[int], true_props) -> tuple[frozenset[int], bool]:
        e = self.event(true_props)
        after, visit = set(), False
        for p in nodes:
            for t, v in self.trans[p][e]:
                after.add(t)
                visit |= v
        return frozenset(after), visit

    def _distances(self) -> list[float]:
        """Fewest non-empty events from each node to its next accepting visit."""
        empty = self._index[frozenset()]
        dist = [math.inf] * self.n_nodes
        changed = True
        while changed:
            changed = False
            for p, row in enumerate(self.trans):
                for e, outs in enumerate(row):
                    cost = 0 if e == empty else 1
                    for t, v in outs:
                        d = cost + (0 if v else dist[t])
                        if d < dist[p]:
                            dist[p], changed = d, True
        return dist

    def distance(self, nodes) -> int:
        return int(min(self._distance[p] for p in nodes))

    # ------------------------------------------------------------ lassos
    def lassos(self, node: int, limit: int = MAX_LASSOS):
        """The lassos from ``node``: ``(prefix, cycle)``, each a tuple of edges
        ``(src, event, dst, visit)``, the cycle closing on a node of the path and holding a
        visit; paths without a node twice, fewest subgoals first, at most ``limit``."""
        empty = self._index[frozenset()]
        out = []
        frontier = [((node,), ())]  # (nodes on the path, edges)
        expanded = 0
        while frontier and len(out) < limit and expanded < 50 * limit:
            nxt = []
            for path, edges in frontier:
                expanded += 1
                p = path[-1]
                for e, outs in self._edges_of(p):
                    for t, v in outs:
                        edge = (p, e, t, v)
                        if t in path:
                            j = path.index(t)
                            cyc = edges[j:] + (edge,)
                            if any(c[3] for c in cyc):
                                out.append((edges[:j], cyc))
                        elif e != empty or not any(q == p for q, _ in outs):
                            nxt.append((path + (t,), edges + (edge,)))
            nxt.sort(key=lambda pe: sum(ed[1] != empty for ed in pe[1]))
            frontier = nxt[: 8 * limit]
        out.sort(key=lambda pc: sum(ed[1] != empty for ed in pc[0] + pc[1]))
        return out[:limit]

    def _edges_of(self, p: int) -> list[tuple[int, list]]:
        """``(event, outs)`` of node ``p`` for the lassos, less the edges of an event of several
        propositions that a non-empty part of it takes too (``{red, magenta}`` where ``{red}``
        goes to the same node with the same visit): one subgoal per way forward."""
        cache = self.__dict__.setdefault("_edge_cache", {})
        if p not in cache:
            rows = list(enumerate(self.trans[p]))
            if not self.single_event:
                taken = [(self.events[e], set(outs)) for e, outs in rows if self.events[e]]
                rows = [
                    (
                        e,
                        [
                            o
                            for o in outs
                            if not any(f < self.events[e] and o in got for f, got in taken)
                        ],
                    )
                    for e, outs in rows
                ]
            cache[p] = rows
        return cache[p]

    def literal(self, e: int) -> Literal | Conjunction | None:
        """The subgoal of event ``e``: its proposition, all of its propositions (a
        `Conjunction`), or None for the empty event."""
        ev = self.events[e]
        return subgoal_of(ev) if ev else None


def _sccs(n: int, succ: list[list[int]]) -> list[int]:
    """Tarjan's strongly connected components, iteratively: the component of every node."""
    index, low, comp = [-1] * n, [0] * n, [-1] * n
    stack, on, counter, ncomp = [], [False] * n, 0, 0
    for root in range(n):
        if index[root] >= 0:
            continue
        work = [(root, 0)]
        while work:
            v, i = work.pop()
            if i == 0:
                index[v] = low[v] = counter
                counter += 1
                stack.append(v)
                on[v] = True
            if i < len(succ[v]):
                work.append((v, i + 1))
                w = succ[v][i]
                if index[w] < 0:
                    work.append((w, 0))
                elif on[w]:
                    low[v] = min(low[v], index[w])
                continue
            if low[v] == index[v]:
                while True:
                    w = stack.pop()
                    on[w] = False
                    comp[w] = ncomp
                    if w == v:
                        break
                ncomp += 1
            if work:
                u = work[-1][0]
                low[u] = min(low[u], low[v])
    return comp


def _graph(n_states, init, k, edges, n_events):
    """The rounds' product (module docstring, 1), pruned to the nodes with a future (2)."""
    if k < 0:
        return None
    if k > MAX_MARKS:
        raise FormulaError(
            f"the task needs {k} acceptance marks, more than MAX_MARKS = {MAX_MARKS}"
        )
    full = (1 << k) - 1
    succ = [[[] for _ in range(n_events)] for _ in range(n_states)]
    for s, d, mask, took in edges:
        for e in took:
            succ[s][e].append((d, mask))
    ids = {(init, 0): 0}
    nodes = [(init, 0)]
    trans = []
    i = 0
    while i < len(nodes):
        q, m = nodes[i]
        row = []
        for e in range(n_events):
            outs = []
            for d, mask in succ[q][e]:
                m2 = m | mask
                visit = m2 == full
                key = (d, 0 if visit else m2)
                if key not in ids:
                    if len(nodes) >= MAX_NODES:
                        raise FormulaError(f"the task's automaton exceeds MAX_NODES = {MAX_NODES}")
                    ids[key] = len(nodes)
                    nodes.append(key)
                outs.append((ids[key], visit))
            row.append(tuple(dict.fromkeys(outs)))
        trans.append(row)
        i += 1
    n = len(nodes)
    plain = [sorted({t for outs in row for t, _ in outs}) for row in trans]
    comp = _sccs(n, plain)
    good = set()
    for p, row in enumerate(trans):
        for outs in row:
            for t, v in outs:
                if v and comp[t] == comp[p]:
                    good.add(comp[p])
    live = [comp[p] in good for p in range(n)]
    changed = True
    while changed:  # backward closure: nodes that reach an accepting component
        changed = False
        for p in range(n):
            if not live[p] and any(live[t] for t in plain[p]):
                live[p], changed = True, True
    if not live[0]:
        return None
    keep = [p for p in range(n) if live[p]]
    new = {p: i for i, p in enumerate(keep)}
    trans = tuple(
        tuple(tuple((new[t], v) for t, v in outs if live[t]) for outs in trans[p]) for p in keep
    )
    names = []
    for p in keep:
        q, m = nodes[p]
        met = "".join(str(b) for b in range(k) if m >> b & 1)
        names.append(f"q{q}" + (f" +{met}" if met else ""))
    return trans, tuple(names), k


class CoSafe(FormulaError):
    """The formula is a guarantee: it ends when done (`fdo.logic.ltl.automaton` runs it).
    ``formula`` is Spot's simplification of it, a syntactic guarantee (no G, R or W)."""

    def __init__(self, formula: LTL):
        super().__init__(f"{str(formula)!r} is a guarantee: a finite task")
        self.formula = formula


@lru_cache(maxsize=128)
def to_buchi(
    formula: LTL, vocabulary: tuple[str, ...], single_event: bool = True, finite_ok: bool = True
):
    """The graph of the infinite-horizon task ``formula`` (module docstring) over the events of
    a world with ``vocabulary``; `FormulaError` if it can never be satisfied, is too big, or
    Spot is missing; `CoSafe` if it is a guarantee and ``finite_ok`` (a finite task)."""
    mentioned = sorted(atoms(formula))
    events = alphabet(mentioned, single_event)
    tables = translate(str(formula), events, finite_ok)
    if isinstance(tables, LTL):
        raise CoSafe(tables)
    n_states, init, k, edges = tables
    graph = _graph(n_states, init, k, edges, len(events))
    if graph is None:
        raise FormulaError(f"{str(formula)!r} can never be satisfied")
    trans, names, marks = graph
    det = all(len(outs) <= 1 for row in trans for outs in row)
    return BuchiAutomaton(formula, vocabulary, single_event, events, trans, names, marks, det)


# ----------------------------------------------------------------- a task in progress


@dataclass(frozen=True)
class BuchiTask:
    """An infinite-horizon LTL task part-way done: its graph and the nodes its runs are in.
    ``str`` is ``ltl:`` and the formula (`describe` adds the nodes)."""

    automaton: BuchiAutomaton
    nodes: frozenset[int]

    infinite = True

    def __str__(self) -> str:
        return "ltl:" + str(self.automaton.formula)

    def describe(self) -> str:
        names = ", ".join(self.automaton.names[p] for p in sorted(self.nodes))
        return f"{self} at {{{names}}}"

    @property
    def mentioned(self) -> frozenset[str]:
        return frozenset(self.automaton.mentioned)

    def status(self) -> Status:
        return Status.OPEN if self.nodes else Status.REJECTED

    def advance(self, symbols) -> tuple[BuchiTask, bool]:
        after, visit = self.automaton.step(self.nodes, symbols)
        return (self if after == self.nodes else BuchiTask(self.automaton, after)), visit

    def falsifying(self, propositions) -> frozenset[str]:
        mine = set(self.automaton.mentioned)
        return frozenset(
            q for q in propositions if q in mine and not self.automaton.step(self.nodes, {q})[0]
        )

    def distance(self) -> int:
        if not self.nodes:
            raise ValueError("a rejected task has no accepting visit ahead")
        return self.automaton.distance(self.nodes)

    def candidates(self, width: int = 8) -> tuple[Candidate, ...]:
        return _candidates(self, int(width))

    def lassos(self, limit: int = MAX_LASSOS):
        """The lassos (`BuchiAutomaton.lassos`) from every node the task is in."""
        out = []
        for p in sorted(self.nodes):
            out += self.automaton.lassos(p, limit)
        return out[:limit]

    def accepts_lasso(self, prefix, cycle) -> bool:
        """Whether some run from here reads ``prefix (cycle)^ω`` with infinitely many visits."""
        a = self.automaton
        nodes = self.nodes
        for symbols in prefix:
            nodes, _ = a.step(nodes, symbols)
        L = len(cycle)
        ev = [a.event(s) for s in cycle]
        start = [(p, 0) for p in nodes]
        seen, stack, succ = set(start), list(start), {}
        while stack:  # the product of the graph with the cycle's positions
            p, i = stack.pop()
            outs = [((t, (i + 1) % L), v) for t, v in a.trans[p][ev[i]]]
            succ[(p, i)] = outs
            for u, _ in outs:
                if u not in seen:
                    seen.add(u)
                    stack.append(u)
        keys = list(seen)
        num = {u: j for j, u in enumerate(keys)}
        comp = _sccs(len(keys), [[num[u] for u, _ in succ[x]] for x in keys])
        return any(v and comp[num[x]] == comp[num[u]] for x in keys for u, v in succ[x])


def _unroll(prefix: list[Literal], cycle: list[Literal], width: int) -> tuple[Literal, ...]:
    if not cycle:
        return tuple(prefix)
    total = max(width, len(prefix) + 2 * len(cycle))
    total = max(min(total, MAX_UNROLL), min(len(prefix) + len(cycle), MAX_UNROLL))
    seq = list(prefix)
    while len(seq) < total:
        seq += cycle
    # a subgoal right after itself is met by staying (a zone) or by stepping off and back (a
    # cell): one subgoal for the options, which never train on a repeat
    return tuple(lit for i, lit in enumerate(seq[:total]) if i == 0 or lit != seq[i - 1])


@lru_cache(maxsize=1 << 12)
def _candidates(task: BuchiTask, width: int) -> tuple[Candidate, ...]:
    a = task.automaton
    out: dict[Candidate, None] = {}
    for prefix, cycle in task.lassos():
        pre = [a.literal(e) for _, e, _, _ in prefix if a.literal(e) is not None]
        hold = None
        if len(cycle) == 1 and cycle[0][0] == cycle[0][2] and a.literal(cycle[0][1]) is not None:
            hold = a.literal(cycle[0][1])  # a self-loop on one proposition: reach it and stay
            seq = tuple(pre) if pre and pre[-1] == hold else (*pre, hold)
        else:
            cyc = [a.literal(e) for _, e, _, _ in cycle if a.literal(e) is not None]
            seq = _unroll(pre, cyc, width)
        out[Candidate(seq, hold)] = None
    return tuple(out)


__all__ = [
    "EXTRA",
    "CoSafe",
    "MAX_MARKS",
    "MAX_NODES",
    "TRANSLATE_SECONDS",
    "BuchiAutomaton",
    "BuchiTask",
    "to_buchi",
    "translate",
]
