"""Algorithm 3: a task as the list of subgoal sequences that satisfy it.

One sequence per path through the choices, a disjunctive literal split into one sequence per
literal. Negated literals stay subgoals (``!e``: reach anything but ``e``); the left side of ``U``
is not a subgoal, it is what the unsafe symbols of Algorithm 2 protect.
"""

from __future__ import annotations

from functools import lru_cache

from fdo.logic.ttl.formula import (
    FALSE,
    TRUE,
    Choice,
    Formula,
    Literal,
    Reach,
    Sequence,
    Until,
    literals,
)


@lru_cache(maxsize=1 << 14)
def _sequences(formula: Formula) -> tuple[tuple[Literal, ...], ...]:
    if formula == TRUE:
        return ((),)
    if formula == FALSE:
        return ()
    if not isinstance(formula, Formula):  # another task kind: its plans (fdo.logic.task)
        return tuple(c.sequence for c in formula.candidates())
    if isinstance(formula, Reach | Until):
        return tuple((lit,) for lit in literals(formula.goal))
    if isinstance(formula, Choice):
        paths = (s for option in formula.options for s in _sequences(option))
        return tuple(dict.fromkeys(paths))
    if isinstance(formula, Sequence):
        paths: tuple[tuple[Literal, ...], ...] = ((),)
        tail: list[Literal] = []  # steps with one sequence, not yet appended to every path
        for step in formula.steps:
            step_paths = _sequences(step)
            if len(step_paths) == 1:  # distinct paths stay distinct: no need to deduplicate
                tail.extend(step_paths[0])
                continue
            if tail:
                rest, tail = tuple(tail), []
                paths = tuple(a + rest for a in paths)
            paths = tuple(dict.fromkeys(a + b for a in paths for b in step_paths))
        rest = tuple(tail)
        return tuple(a + rest for a in paths) if rest else paths
    raise TypeError(f"not a formula: {formula!r}")


def decompose(formula: Formula) -> list[list[Literal]]:
    """The subgoal sequences of ``formula``, in printing order, without duplicates.

    ``a ; (b | c) ; (d | e)`` gives ``[a,b,d] [a,b,e] [a,c,d] [a,c,e]``. ``TRUE`` gives ``[[]]``
    (nothing left to reach), ``FALSE`` gives ``[]``. The lists are fresh: callers may pop them.
    """
    return [list(s) for s in _sequences(formula)]


def depth(formula: Formula) -> int:
    """The length of the shortest subgoal sequence (Appendix A.3); ``TRUE`` has depth 0."""
    if formula == FALSE:
        raise ValueError("false has no subgoal sequence, hence no depth")
    return _depth(formula)


@lru_cache(maxsize=1 << 14)
def _depth(formula: Formula) -> int:
    if not isinstance(formula, Formula):
        return formula.distance()
    if isinstance(formula, Reach | Until):
        return 1
    if isinstance(formula, Sequence):
        return sum(map(_depth, formula.steps))
    if isinstance(formula, Choice):
        return min(map(_depth, formula.options))
    return 0
