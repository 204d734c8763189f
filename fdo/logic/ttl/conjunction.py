"""Subgoals of several propositions at once: `Conjunction`, reached where all of them hold, and
the helpers that make and read positive subgoals (docs/logic.md, "Several propositions at once").
"""

from __future__ import annotations

from collections.abc import Set
from dataclasses import dataclass

from fdo.logic.ttl.formula import Literal, _check_name


@dataclass(frozen=True, slots=True)
class Conjunction:
    """A subgoal of several propositions at once (an *assignment*: ``blue & green``), reached
    where all of them hold, whatever else holds too; only worlds whose steps may hold several
    propositions (``single_label = False``) produce one (docs/logic.md, "Several propositions
    at once"). ``names`` are sorted and at least two: one name is a `Literal`."""

    names: tuple[str, ...]

    def __post_init__(self) -> None:
        if len(self.names) < 2 or tuple(sorted(set(self.names))) != tuple(self.names):
            raise ValueError(
                f"a conjunction names two or more sorted propositions, not {self.names!r}"
            )
        for name in self.names:
            _check_name(name)

    negated = False

    def reached(self, symbols: Set[str]) -> bool:
        return set(self.names) <= set(symbols)

    def __str__(self) -> str:
        return " & ".join(self.names)


def subgoal_of(names) -> Literal | Conjunction:
    """The positive subgoal "all of ``names`` hold": a `Literal` for one name, else a
    `Conjunction`."""
    names = tuple(sorted(set(names)))
    if not names:
        raise ValueError("a subgoal names at least one proposition")
    return Literal(names[0]) if len(names) == 1 else Conjunction(names)


def subgoal_names(subgoal) -> frozenset[str]:
    """The propositions a positive subgoal asks for together (a literal's one name)."""
    if isinstance(subgoal, Conjunction):
        return frozenset(subgoal.names)
    return frozenset((subgoal.name,))


__all__ = ["Conjunction", "subgoal_names", "subgoal_of"]
