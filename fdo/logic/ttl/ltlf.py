"""Translation of a task into LTLf, in the text syntax of the ``flloat`` package.

Used as an independent oracle for :func:`fdo.logic.satisfies` (docs/logic.md, "LTLf
translation"): ``reach(l)`` is ``F ev(l)``, ``l U l'`` is ``hold(l) U ev(l')``, a sequence nests as
``h1 U (e1 & X(h2 U (e2 & X(…))))`` with strong next, and a choice is ``|`` after distributing
sequences over choices.
"""

from __future__ import annotations

from collections.abc import Iterable

from fdo.logic.ttl.formula import (
    FALSE,
    TRUE,
    Choice,
    Formula,
    LiteralLike,
    Reach,
    Until,
    literals,
)
from fdo.logic.ttl.formula import propositions as mentioned

_Path = tuple[tuple[LiteralLike | None, LiteralLike], ...]  # (hold or None for reach, goal)


def _paths(formula: Formula) -> tuple[_Path, ...]:
    if isinstance(formula, Reach):
        return (((None, formula.goal),),)
    if isinstance(formula, Until):
        return (((formula.hold, formula.goal),),)
    if isinstance(formula, Choice):
        return tuple(p for option in formula.options for p in _paths(option))
    paths: tuple[_Path, ...] = ((),)
    tail: list = []  # steps with one path, not yet appended to every path (long chains)
    for step in formula.steps:
        step_paths = _paths(step)
        if len(step_paths) == 1:
            tail.extend(step_paths[0])
            continue
        if tail:
            rest, tail = tuple(tail), []
            paths = tuple(a + rest for a in paths)
        paths = tuple(a + b for a in paths for b in step_paths)
    rest = tuple(tail)
    return tuple(a + rest for a in paths) if rest else paths


def _disjunction(terms: list[str]) -> str:
    if not terms:
        return "false"
    return terms[0] if len(terms) == 1 else f"({' | '.join(terms)})"


def to_ltlf(formula: Formula, propositions: Iterable[str]) -> str:
    """The LTLf formula (flloat syntax) equivalent to ``formula`` over the propositions given.

    ``ev(!a)`` is the disjunction of the other propositions, so the answer depends on the
    vocabulary; the formula's own propositions are always part of it.
    """
    if formula == TRUE:
        return "true"
    if formula == FALSE:
        return "false"
    vocabulary = sorted(set(propositions) | mentioned(formula))

    def ev(literal: LiteralLike) -> str:
        terms: list[str] = []
        for lit in literals(literal):
            if lit.negated:
                terms.extend(b for b in vocabulary if b != lit.name)
            else:
                terms.append(lit.name)
        return _disjunction(list(dict.fromkeys(terms)))

    def hold(literal: LiteralLike) -> str:
        return _disjunction([("!" if lit.negated else "") + lit.name for lit in literals(literal)])

    def chain(path: _Path) -> str:
        # (h1 U (e1 & X((h2 U e2)))), written front to back: a long chain is not re-copied
        parts = []
        for k, (held, goal) in enumerate(path):
            body = ev(goal) if k == len(path) - 1 else f"({ev(goal)} & X("
            parts.append(f"(F {body}" if held is None else f"({hold(held)} U {body}")
        return "".join(parts) + ")" + ")))" * (len(path) - 1)

    return " | ".join(chain(p) for p in _paths(formula))
