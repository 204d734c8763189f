"""Task Temporal Logic (TTL) formulas as immutable, hashable values.

The grammar (docs/logic.md, "Text form")::

    l ::= a | !a | l | l'          literal (Literal, AnyOf)
    α ::= l | l U l'               Reach, Until
    φ ::= α | φ ; φ' | φ | φ'      Sequence, Choice

plus the constants ``TRUE`` (already satisfied) and ``FALSE`` (can no longer be satisfied) that
progression produces.

Values are kept in one normal form so that equality is structural: sequences are flat tuples of
steps, choices are flat, deduplicated and sorted by their printed form, and the reach options of a
choice are merged into one disjunctive literal (``a | b`` reaches either, whichever way it is
read). Build compound formulas with :func:`seq`, :func:`choice` and :func:`any_of`, which also
absorb the constants; ``str()`` prints text that :func:`fdo.logic.parse` reads back to an equal
value.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Set
from dataclasses import dataclass, field
from functools import lru_cache

_NAME = re.compile(r"[a-z_][a-z0-9_]*")
RESERVED_NAMES = frozenset({"true", "false"})

MAX_NESTING = 32
"""The deepest that sequences may nest inside one another (see :func:`nesting`).

Printing, hashing, progression, decomposition, satisfaction and the LTLf translation recurse
once per level of nesting, printing being the greediest at about 10 Python frames per level, so
at this limit every function of the package stays under about a third of Python's default
recursion limit of 1000. Tasks in practice nest 1 to 3 deep. Long flat chains (``a ; b ; …``,
``a | b | …``) are not nested and have no length limit."""


class FormulaError(ValueError):
    """A formula that does not parse, or nests deeper than :data:`MAX_NESTING`.

    ``position`` is a 0-based index into ``text``; both are ``None`` for a formula built in code
    rather than parsed. ``message`` is the description without the position.
    """

    def __init__(self, message: str, position: int | None = None, text: str | None = None) -> None:
        super().__init__(message if position is None else f"{message} (at position {position})")
        self.message = message
        self.position = position
        self.text = text


def _too_deep() -> FormulaError:
    return FormulaError(
        f"formula nested too deeply: sequences nest more than MAX_NESTING = {MAX_NESTING} levels "
        "(each step of a sequence that is a choice of sequences adds a level)"
    )


def _check_name(name: str) -> None:
    if not isinstance(name, str) or not _NAME.fullmatch(name) or name in RESERVED_NAMES:
        raise ValueError(
            f"invalid proposition name {name!r}: expected [a-z_][a-z0-9_]* other than "
            "'true'/'false'"
        )


@dataclass(frozen=True, slots=True)
class Literal:
    """An atomic literal: proposition ``name`` (``a``) or its negation (``!a``).

    As a subgoal a literal is *reached*; on the left of ``U`` it is *held* (docs/logic.md,
    "Reached and held").
    """

    name: str
    negated: bool = False

    def __post_init__(self) -> None:
        _check_name(self.name)

    def reached(self, symbols: Set[str]) -> bool:
        """``a``: ``a`` occurs; ``!a``: some proposition other than ``a`` occurs."""
        if self.negated:
            return len(symbols) > 1 or (len(symbols) == 1 and self.name not in symbols)
        return self.name in symbols

    def held(self, symbols: Set[str]) -> bool:
        """``a``: ``a`` occurs; ``!a``: ``a`` does not occur."""
        return (self.name in symbols) != self.negated

    def __str__(self) -> str:
        return f"!{self.name}" if self.negated else self.name


def _literal_key(literal: Literal) -> tuple[str, bool]:
    return (literal.name, literal.negated)


@dataclass(frozen=True, slots=True)
class AnyOf:
    """A disjunctive literal ``l | l' | …``: reached (held) when any of its literals is."""

    options: tuple[Literal, ...]

    def __post_init__(self) -> None:
        options = tuple(sorted(set(self.options), key=_literal_key))
        if len(options) < 2 or not all(isinstance(o, Literal) for o in options):
            raise ValueError("AnyOf needs two or more distinct Literals; use any_of() to build one")
        object.__setattr__(self, "options", options)

    def reached(self, symbols: Set[str]) -> bool:
        return any(o.reached(symbols) for o in self.options)

    def held(self, symbols: Set[str]) -> bool:
        return any(o.held(symbols) for o in self.options)

    def __str__(self) -> str:
        return " | ".join(map(str, self.options))


LiteralLike = Literal | AnyOf


def any_of(*literals: LiteralLike) -> LiteralLike:
    """The disjunction of ``literals``, flattened; a single literal is returned as is."""
    flat: list[Literal] = []
    for literal in literals:
        flat.extend(literal.options if isinstance(literal, AnyOf) else (literal,))
    unique = set(flat)
    if not unique:
        raise ValueError("any_of() needs at least one literal")
    return flat[0] if len(unique) == 1 else AnyOf(tuple(unique))


def _atom(literal: LiteralLike) -> str:
    """A literal as an operand: a disjunction needs parentheses."""
    return f"({literal})" if isinstance(literal, AnyOf) else str(literal)


class Formula:
    """Base class of TTL formulas. Subclasses are frozen dataclasses. A formula is a task of the
    task protocol (`fdo.logic.task`): a finite one, progressed step by step."""

    __slots__ = ()
    _nesting = 0  # see nesting(); Sequence and Choice store their own
    infinite = False

    # ----------------------------------------------------------- the task protocol
    def status(self):
        from fdo.logic.task import Status

        return Status.OPEN

    def advance(self, symbols):
        """Progression through one step; the step is an accepting visit when it satisfies the
        formula."""
        from fdo.logic.ttl.progression import progress

        after = progress(self, symbols)
        return after, after == TRUE

    def candidates(self, width: int = 8):
        """The subgoal sequences of Algorithm 3 (`fdo.logic.decompose`), none held."""
        from fdo.logic.task import Candidate
        from fdo.logic.ttl.decomposition import decompose

        return tuple(Candidate(tuple(s)) for s in decompose(self) if s)

    def falsifying(self, propositions) -> frozenset[str]:
        from fdo.logic.ttl.progression import unsafe_symbols

        return frozenset(unsafe_symbols(self, propositions))

    def distance(self) -> int:
        from fdo.logic.ttl.decomposition import depth

        return depth(self)

    @property
    def mentioned(self) -> frozenset[str]:
        return propositions(self)


@dataclass(frozen=True, slots=True)
class Constant(Formula):
    """``true`` (the task is satisfied) or ``false`` (it cannot be satisfied any more)."""

    value: bool

    def __str__(self) -> str:
        return "true" if self.value else "false"

    def status(self):
        from fdo.logic.task import Status

        return Status.ACCEPTED if self.value else Status.REJECTED

    def advance(self, symbols):
        return self, False

    def candidates(self, width: int = 8):
        return ()

    def falsifying(self, propositions) -> frozenset[str]:
        return frozenset()

    @property
    def mentioned(self) -> frozenset[str]:
        return frozenset()


TRUE = Constant(True)
FALSE = Constant(False)


@dataclass(frozen=True, slots=True)
class Reach(Formula):
    """Reach ``goal``: complete at the first-or-later step where the goal is reached."""

    goal: LiteralLike

    def __post_init__(self) -> None:
        if not isinstance(self.goal, Literal | AnyOf):
            raise TypeError(f"Reach needs a Literal or AnyOf, got {self.goal!r}")

    def __str__(self) -> str:
        return str(self.goal)


@dataclass(frozen=True, slots=True)
class Until(Formula):
    """``hold U goal``: reach ``goal`` while ``hold`` is held at every earlier step."""

    hold: LiteralLike
    goal: LiteralLike

    def __post_init__(self) -> None:
        if not isinstance(self.hold, Literal | AnyOf) or not isinstance(self.goal, Literal | AnyOf):
            raise TypeError("both operands of Until must be a Literal or AnyOf")

    def __str__(self) -> str:
        return f"{_atom(self.hold)} U {_atom(self.goal)}"


def _step_text(step: Formula) -> str:
    """A sequence step; anything but a single literal is parenthesised for readability."""
    if isinstance(step, Reach) and isinstance(step.goal, Literal):
        return str(step)
    return f"({step})"


@dataclass(frozen=True, slots=True)
class Sequence(Formula):
    """``s1 ; s2 ; …``: each step completes strictly after the previous one."""

    steps: tuple[Formula, ...]
    _nesting: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        deepest = 0
        for step in self.steps:  # one pass: check the types, find the deepest step
            if not isinstance(step, _STEP_TYPES):
                deepest = -1
                break
            if step._nesting > deepest:
                deepest = step._nesting
        if len(self.steps) < 2 or deepest < 0:
            raise ValueError(
                "Sequence needs two or more Reach/Until/Choice steps; use seq() to build one"
            )
        if deepest >= MAX_NESTING:
            raise _too_deep()
        object.__setattr__(self, "_nesting", deepest + 1)

    def __str__(self) -> str:
        return " ; ".join(map(_step_text, self.steps))


@lru_cache(maxsize=1 << 16)
def _text(formula: Formula) -> str:
    return str(formula)


def _option_text(option: Formula) -> str:
    return f"({option})" if isinstance(option, Sequence | Until) else str(option)


@dataclass(frozen=True, slots=True)
class Choice(Formula):
    """``o1 | o2 | …``: any one option completes. Options are kept sorted by printed form."""

    options: tuple[Formula, ...]
    _nesting: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        deepest, reaches = 0, 0
        for option in self.options:  # one pass: check the types, count reaches, find the deepest
            if not isinstance(option, _OPTION_TYPES):
                deepest = -1
                break
            if option._nesting > deepest:
                deepest = option._nesting
            reaches += isinstance(option, Reach)
        options = tuple(sorted(set(self.options), key=_text)) if deepest >= 0 else ()
        if len(options) < 2:
            raise ValueError(
                "Choice needs two or more Reach/Until/Sequence options; use choice() to build one"
            )
        if reaches > 1 and sum(isinstance(o, Reach) for o in options) > 1:
            raise ValueError("a Choice holds at most one Reach option; use choice() to merge them")
        object.__setattr__(self, "options", options)
        object.__setattr__(self, "_nesting", deepest)

    def __str__(self) -> str:
        return " | ".join(map(_option_text, self.options))


_STEP_TYPES = (Reach, Until, Choice)
_OPTION_TYPES = (Reach, Until, Sequence)


def nesting(formula: Formula) -> int:
    """How deep sequences nest in ``formula``: 0 for a literal, an until or a constant, and one
    more than its deepest step for a sequence (``a ; b`` is 1, ``a ; (b | c ; d)`` is 2); a
    choice nests as deep as its deepest option. Never above :data:`MAX_NESTING`; progression
    never increases it."""
    if not isinstance(formula, Formula):
        raise TypeError(f"expected a Formula, got {formula!r}")
    return formula._nesting


def as_formula(part: Formula | LiteralLike) -> Formula:
    """A literal given where a formula is expected means "reach it"."""
    if isinstance(part, Literal | AnyOf):
        return Reach(part)
    if not isinstance(part, Formula):
        raise TypeError(f"expected a Formula or a literal, got {part!r}")
    return part


def seq(*parts: Formula | LiteralLike) -> Formula:
    """The sequence of ``parts``, flattened. ``TRUE`` steps vanish, a ``FALSE`` step is fatal.

    ``seq(*literals)`` turns a subgoal sequence from :func:`fdo.logic.decompose` into a task.
    Raises :class:`FormulaError` if the result would nest deeper than :data:`MAX_NESTING`.
    """
    steps: list[Formula] = []
    for part in map(as_formula, parts):
        if part == FALSE:
            return FALSE
        if part == TRUE:
            continue
        steps.extend(part.steps if isinstance(part, Sequence) else (part,))
    if not steps:
        return TRUE
    return steps[0] if len(steps) == 1 else Sequence(tuple(steps))


def choice(*parts: Formula | LiteralLike) -> Formula:
    """The choice among ``parts``: flattened, deduplicated, reach options merged.

    ``FALSE`` options are dropped; a ``TRUE`` option makes the whole choice ``TRUE`` (progression
    only ever produces constants for a whole task, where that is exact).
    """
    options: set[Formula] = set()
    goals: list[LiteralLike] = []
    for part in map(as_formula, parts):
        if part == TRUE:
            return TRUE
        for option in part.options if isinstance(part, Choice) else (part,):
            if isinstance(option, Reach):
                goals.append(option.goal)
            elif option != FALSE:
                options.add(option)
    if goals:
        options.add(Reach(any_of(*goals)))
    if not options:
        return FALSE
    if len(options) == 1:
        return options.pop()
    return Choice(tuple(options))


def literals(literal: LiteralLike) -> tuple[Literal, ...]:
    """The atomic literals of a (possibly disjunctive) literal, in printing order."""
    return literal.options if isinstance(literal, AnyOf) else (literal,)


@lru_cache(maxsize=1 << 14)
def propositions(formula: Formula) -> frozenset[str]:
    """The proposition names that ``formula`` mentions."""
    if isinstance(formula, Reach):
        return frozenset(lit.name for lit in literals(formula.goal))
    if isinstance(formula, Until):
        return frozenset(lit.name for lit in literals(formula.hold) + literals(formula.goal))
    if isinstance(formula, Sequence):
        return frozenset().union(*map(propositions, formula.steps))
    if isinstance(formula, Choice):
        return frozenset().union(*map(propositions, formula.options))
    if isinstance(formula, Constant):
        return frozenset()
    return frozenset(formula.mentioned)  # an LTL task's (the task protocol)


def size(formula: Formula) -> int:
    """The number of nodes (steps, options, literals) of ``formula``; a constant counts 1."""
    if isinstance(formula, Reach):
        return 1 + len(literals(formula.goal))
    if isinstance(formula, Until):
        return 1 + len(literals(formula.hold)) + len(literals(formula.goal))
    if isinstance(formula, Sequence):
        return 1 + sum(map(size, formula.steps))
    if isinstance(formula, Choice):
        return 1 + sum(map(size, formula.options))
    return 1


def _symbols(symbols: Iterable[str]) -> frozenset[str]:
    """Normalise a step's symbols; a bare string is almost always a mistake (``"wood"``)."""
    if isinstance(symbols, frozenset):
        return symbols
    if isinstance(symbols, str):
        raise TypeError(f"expected a set of proposition names, got the string {symbols!r}")
    return frozenset(symbols)
