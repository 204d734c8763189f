"""Satisfaction of a task by a finite trace, written from the definition in docs/logic.md
("Satisfaction").

``φ`` *completes at step j, started at step i*; a trace satisfies ``φ`` iff ``φ`` started at 0
completes somewhere. This module does not use progression, so the two can test each other.
"""

from __future__ import annotations

from collections.abc import Iterable
from collections.abc import Sequence as TraceLike

from fdo.logic.ttl.formula import FALSE, TRUE, Choice, Formula, Reach, Sequence, Until


def satisfies(formula: Formula, trace: TraceLike[Iterable[str]]) -> bool:
    """Whether ``trace`` (one set of true propositions per step) satisfies ``formula``.

    ``TRUE`` is satisfied by every trace, the empty one included; ``FALSE`` by none.
    """
    if formula == TRUE:
        return True
    if formula == FALSE:
        return False
    steps = [frozenset(s) for s in trace]
    n = len(steps)
    memo: dict[tuple[Formula, int], frozenset[int]] = {}

    def ends(f: Formula, i: int) -> frozenset[int]:
        """Every j at which ``f``, started at i, completes."""
        key = (f, i)
        if key in memo:
            return memo[key]
        if isinstance(f, Reach):
            out = frozenset(j for j in range(i, n) if f.goal.reached(steps[j]))
        elif isinstance(f, Until):
            found = []
            for j in range(i, n):
                if f.goal.reached(steps[j]):
                    found.append(j)
                if not f.hold.held(steps[j]):  # needed at j for every later completion
                    break
            out = frozenset(found)
        elif isinstance(f, Choice):
            out = frozenset().union(*(ends(o, i) for o in f.options))
        elif isinstance(f, Sequence):
            current = frozenset((i - 1,))  # completion times of the steps so far
            for step in f.steps:
                current = frozenset(j for t in current for j in ends(step, t + 1))
            out = current
        else:
            raise TypeError(f"not a formula: {f!r}")
        memo[key] = out
        return out

    return bool(ends(formula, 0))
