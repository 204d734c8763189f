"""Progression of LTL (negation normal form) over the canonical monotone DNF: the states of
`fdo.logic.ltl.automaton`'s automata and their algebra, with the size limits that keep a big task's
construction within seconds (`MAX_TERMS`, `MAX_WORK`). Described in that module's docstring,
step 2.
"""

from __future__ import annotations

from functools import lru_cache

from fdo.logic.ltl.syntax import LTL
from fdo.logic.ttl.formula import FormulaError

MAX_TERMS = 4096
"""The most terms a progression may have."""

MAX_WORK = 3_000_000
"""The most work (term comparisons in the DNF reductions, summed over one automaton's
construction) an automaton may take; a bigger one is refused as soon as the budget runs out,
within a few seconds, instead of after minutes."""


class _Budget:
    """The work left to the automaton under construction (`MAX_WORK`)."""

    left = MAX_WORK

    @classmethod
    def reset(cls, budget: int = MAX_WORK) -> None:
        cls.left = budget

    @classmethod
    def spend(cls, units: int) -> None:
        cls.left -= units
        if cls.left < 0:
            raise FormulaError(
                f"the task's automaton is too large to build (its construction exceeds "
                f"MAX_WORK = {MAX_WORK:,} term comparisons); split the task into smaller ones"
            )


Term = frozenset  # of atoms (LTL nodes with op ap, nap, X, U, R)
DNF = frozenset  # of terms
TRUE_DNF: DNF = frozenset({frozenset()})
FALSE_DNF: DNF = frozenset()


# ----------------------------------------------------------------- canonical monotone DNF


@lru_cache(maxsize=1 << 16)
def _text(f: LTL) -> str:
    return str(f)


@lru_cache(maxsize=1 << 18)
def _implies(p: LTL, q: LTL) -> bool:
    """A sound (not complete) check that ``p`` implies ``q`` on every trace, for NNF nodes.
    Used only to drop redundant atoms and terms, so a missed implication costs states (which
    minimisation merges again), never correctness."""
    if p == q or q.op == "true" or p.op == "false":
        return True
    if p.op == "|":
        return all(_implies(x, q) for x in p.args)
    if q.op == "&":
        return all(_implies(p, y) for y in q.args)
    if p.op == "&" and any(_implies(x, q) for x in p.args):
        return True
    if q.op == "|" and any(_implies(p, y) for y in q.args):
        return True
    if q.op == "U":
        hold, goal = q.args
        if _implies(p, goal):  # goal now: hold U goal at once
            return True
        if p.op == "U" and _implies(p.args[0], hold) and _implies(p.args[1], goal):
            return True
        if hold.op == "true":  # q = F goal: X F goal, F F goal and (a U F goal) imply it
            if p.op == "X" and _implies(p.args[0], q):
                return True
            if p.op == "U" and _implies(p.args[1], q):
                return True
    if q.op == "R":
        if p.op == "R" and _implies(p.args[0], q.args[0]) and _implies(p.args[1], q.args[1]):
            return True
        if _implies(p, q.args[0]) and _implies(p, q.args[1]):  # both now: released at once
            return True
    if p.op == "X" and q.op == "X":
        return _implies(p.args[0], q.args[0])
    return False


def _term_implies(t: frozenset, k: frozenset) -> bool:
    """Conjunction ``t`` implies conjunction ``k``: every atom of ``k`` follows from one of t."""
    return all(any(_implies(a, b) for a in t) for b in k)


def _reduce_term(t: frozenset) -> frozenset:
    """Drop every atom that another atom of the conjunction implies (of equivalent atoms, the
    one printed first stays)."""
    atoms_ = sorted(t, key=_text)
    keep = [
        x
        for i, x in enumerate(atoms_)
        if not any(
            j != i and _implies(y, x) and (j < i or not _implies(x, y))
            for j, y in enumerate(atoms_)
        )
    ]
    return frozenset(keep)


def _absorb(terms) -> DNF:
    """The DNF with every term that implies another dropped (of equivalent terms, the first in
    (size, text) order stays) and every term reduced (`_reduce_term`)."""
    terms = list(terms)
    _Budget.spend(sum(len(t) ** 2 for t in terms))  # _reduce_term compares atoms pairwise
    reduced = {_reduce_term(t) for t in terms}
    if frozenset() in reduced:
        return TRUE_DNF
    _Budget.spend(len(reduced) ** 2)
    if len(reduced) > 8 * MAX_TERMS:  # too many to reduce below MAX_TERMS in reasonable time
        raise FormulaError(f"a progression of the formula exceeds MAX_TERMS = {MAX_TERMS} terms")
    order = sorted(reduced, key=lambda t: (len(t), sorted(map(_text, t))))
    kept: list[frozenset] = []
    for i, t in enumerate(order):
        if any(_term_implies(t, k) for k in kept):
            continue
        if any(_term_implies(t, k) and not _term_implies(k, t) for k in order[i + 1 :]):
            continue
        kept.append(t)
    if len(kept) > MAX_TERMS:
        raise FormulaError(f"a progression of the formula exceeds MAX_TERMS = {MAX_TERMS} terms")
    return frozenset(kept)


def _consistent(term: frozenset) -> bool:
    pos = {a.args[0] for a in term if a.op == "ap"}
    return not any(a.op == "nap" and a.args[0] in pos for a in term)


def _or(a: DNF, b: DNF) -> DNF:
    if a == TRUE_DNF or b == TRUE_DNF:
        return TRUE_DNF
    return _absorb(a | b)


def _and(a: DNF, b: DNF) -> DNF:
    if not a or not b:
        return FALSE_DNF
    _Budget.spend(len(a) * len(b))
    return _absorb(t for x in a for y in b if _consistent(t := x | y))


def _dnf(f: LTL) -> DNF:
    """``f`` (NNF) as a DNF over its atoms, without progressing it."""
    if f.op == "true":
        return TRUE_DNF
    if f.op == "false":
        return FALSE_DNF
    if f.op == "&":
        out = TRUE_DNF
        for a in f.args:
            out = _and(out, _dnf(a))
        return out
    if f.op == "|":
        out = FALSE_DNF
        for a in f.args:
            out = _or(out, _dnf(a))
        return out
    return frozenset({frozenset({f})})


@lru_cache(maxsize=1 << 16)
def _prog(f: LTL, event: frozenset[str]) -> DNF:
    """prog(σ, f) for an NNF node (module docstring)."""
    op = f.op
    if op == "true":
        return TRUE_DNF
    if op == "false":
        return FALSE_DNF
    if op == "ap":
        return TRUE_DNF if f.args[0] in event else FALSE_DNF
    if op == "nap":
        return FALSE_DNF if f.args[0] in event else TRUE_DNF
    if op == "X":
        return _dnf(f.args[0])
    if op == "&":
        out = TRUE_DNF
        for a in f.args:
            out = _and(out, _prog(a, event))
        return out
    if op == "|":
        out = FALSE_DNF
        for a in f.args:
            out = _or(out, _prog(a, event))
        return out
    me = frozenset({frozenset({f})})
    left, right = (_prog(a, event) for a in f.args)
    if op == "U":
        return _or(right, _and(left, me))
    if op == "R":
        return _and(right, _or(left, me))
    raise TypeError(f"not an NNF formula: {f!r}")


def _progress_dnf(state: DNF, event: frozenset[str]) -> DNF:
    out = FALSE_DNF
    for term in state:
        t = TRUE_DNF
        for atom in term:
            t = _and(t, _prog(atom, event))
            if not t:
                break
        out = _or(out, t)
        if out == TRUE_DNF:
            break
    return out


def _show_dnf(state: DNF) -> str:
    terms = sorted(
        (sorted((_pretty(a) for a in t), key=str) for t in state), key=lambda t: list(map(str, t))
    )
    ors = [t[0] if len(t) == 1 else LTL("&", tuple(t)) for t in terms]
    if not ors:
        return "false"
    return str(
        LTL("true") if ors == [LTL("&", ())] else ors[0] if len(ors) == 1 else LTL("|", tuple(ors))
    )


def _pretty(f: LTL) -> LTL:
    """NNF back to readable LTL: ``true U φ`` is ``F φ``, ``false R φ`` is ``G φ``."""
    if f.op in ("ap", "nap", "true", "false"):
        return f
    args = tuple(_pretty(a) for a in f.args)
    if f.op == "U" and args[0].op == "true":
        return LTL("F", (args[1],))
    if f.op == "R" and args[0].op == "false":
        return LTL("G", (args[1],))
    return LTL(f.op, args)
