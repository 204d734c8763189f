"""The task protocol: the one way a task reaches the planner, the evaluation, the task wrapper,
the formula baselines and the CLI, whatever language it was written in.

Three kinds implement it: TTL formulas (`fdo.logic.Formula`, the constants ``TRUE`` and
``FALSE`` included), co-safe LTL tasks (`fdo.logic.AutomatonTask`, a minimal deterministic
automaton) and infinite-horizon LTL tasks (`fdo.logic.BuchiTask`, a Büchi automaton translated
by Spot). A task is an immutable, hashable value: the task *as it stands* after the steps read
so far. What it answers:

* `Task.status`: `Status.OPEN`, `Status.ACCEPTED` (a good prefix has been read: a finite task
  is done) or `Status.REJECTED` (no continuation can satisfy it). An infinite-horizon task is
  never accepted: it stays open for as long as it can still be satisfied.
* `Task.advance`: the task after one step whose true propositions are ``symbols``, and whether
  that step was an *accepting visit*: for a finite task the step that accepts it, for an
  infinite one the completion of a round of its Büchi condition (docs/logic.md, "Accepting
  visits").
* `Task.candidates`: the reach-avoid subgoal sequences the planner ranks from here: for a
  finite task its sequences to acceptance (Algorithm 3), for an infinite one its lassos (a
  prefix, then the cycle unrolled), each with the literal to hold once reached, if any.
* `Task.falsifying`: the propositions whose occurrence alone would reject it.
* `Task.distance`: the fewest subgoals to the next accepting visit (a finite task: its depth).
* `Task.mentioned`: the propositions it names; ``Task.infinite``: whether it never ends.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable
from typing import TYPE_CHECKING, NamedTuple, Protocol, runtime_checkable

if TYPE_CHECKING:
    from fdo.logic.ttl.formula import Literal


class Status(enum.Enum):
    OPEN = "open"
    ACCEPTED = "accepted"
    REJECTED = "rejected"


class Candidate(NamedTuple):
    """One plan the planner can rank: ``sequence``, the subgoals in order (what V(s; xi) and the
    options read), and ``hold``, the literal the plan then keeps holding (a Büchi cycle that
    is a self-loop on one proposition: ``F G x`` is reach ``x`` and stay), or None."""

    sequence: tuple[Literal, ...]
    hold: Literal | None = None


@runtime_checkable
class Task(Protocol):
    """What every task kind answers (module docstring)."""

    infinite: bool

    def status(self) -> Status: ...

    def advance(self, symbols: frozenset[str]) -> tuple[Task, bool]: ...

    def candidates(self, width: int) -> tuple[Candidate, ...]: ...

    def falsifying(self, propositions: Iterable[str]) -> frozenset[str]: ...

    def distance(self) -> int: ...

    @property
    def mentioned(self) -> frozenset[str]: ...


def status(task: Task) -> Status:
    return task.status()


def is_open(task: Task) -> bool:
    """Still running: neither accepted nor rejected."""
    return task.status() is Status.OPEN


def is_accepted(task: Task) -> bool:
    return task.status() is Status.ACCEPTED


def is_rejected(task: Task) -> bool:
    return task.status() is Status.REJECTED


def advance(task: Task, symbols: Iterable[str]) -> tuple[Task, bool]:
    """``(task after the step, whether the step was an accepting visit)``."""
    return task.advance(frozenset(symbols))


def candidates(task: Task, width: int = 8) -> tuple[Candidate, ...]:
    """The plans of ``task`` from its present state (`Task.candidates`); ``width``: how long a
    sequence the agent reads (an infinite task's cycle is unrolled to it, at least twice)."""
    return task.candidates(int(width))


def falsifying(task: Task, propositions: Iterable[str]) -> frozenset[str]:
    return task.falsifying(tuple(propositions))


def is_infinite(task: Task) -> bool:
    return bool(getattr(task, "infinite", False))


def accepts_lasso(task, prefix, cycle) -> bool:
    """Whether the infinite word ``prefix (cycle)^ω`` satisfies ``task`` (a task, or task text
    for `fdo.logic.parse_task`); ``prefix`` and ``cycle`` are lists of sets of propositions, the
    ones true at each step, and ``cycle`` is not empty. A finite task is satisfied when some
    prefix of the word is accepted; an infinite one when its Büchi automaton has a run with
    infinitely many accepting visits (docs/logic.md)."""
    from fdo.logic.ltl.tasks import parse_task

    if isinstance(task, str):
        task = parse_task(task)
    prefix = [frozenset(s) for s in prefix]
    cycle = [frozenset(s) for s in cycle]
    if not cycle:
        raise ValueError("a lasso's cycle must hold at least one step")
    lasso = getattr(task, "accepts_lasso", None)
    if lasso is not None:
        return bool(lasso(prefix, cycle))
    # a finite task: read the word until accepted, rejected or back where it was
    for symbols in prefix:
        if not is_open(task):
            break
        task, _ = task.advance(symbols)
    seen = set()
    i = 0
    while is_open(task) and (task, i) not in seen:
        seen.add((task, i))
        task, _ = task.advance(cycle[i])
        i = (i + 1) % len(cycle)
    return is_accepted(task)


__all__ = [
    "Candidate",
    "Status",
    "Task",
    "accepts_lasso",
    "advance",
    "candidates",
    "falsifying",
    "is_accepted",
    "is_infinite",
    "is_open",
    "is_rejected",
    "status",
]
