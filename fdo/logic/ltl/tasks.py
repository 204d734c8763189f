"""Task text in either language, and the LTL task sets the peers publish.

``parse_task("ltl:F (a & F b)")`` is an LTL task (`fdo.logic.ltl.automaton.AutomatonTask`), any
other text a TTL formula (`fdo.logic.parse`). The sets:

* ``deepltl-letter``: DeepLTL's five finite LetterWorld tasks (its
  ``eval_test_tasks_finite.py``), `DEEPLTL_LETTER`.
* ``deepltl-zones``: DeepLTL's six finite tasks of its PointLtl2 zone world, `DEEPLTL_ZONES`.
* ``deepltl-letter-infinite``, ``deepltl-zones-infinite``: DeepLTL's infinite-horizon tasks of
  the same worlds (`DEEPLTL_LETTER_INFINITE`, `DEEPLTL_ZONES_INFINITE`), which never end.
* ``deepltl-flat``, ``deepltl-flat-infinite``: DeepLTL's five finite and three
  infinite-horizon FlatWorld tasks (`DEEPLTL_FLAT`, `DEEPLTL_FLAT_INFINITE`).
* ``ltl2action-eventually``: LTL2Action's Eventually family: a conjunction of 1-4 sequences
  ``F (s1 & F (s2 & ...))`` of 1-5 steps, each step a proposition (p = .75) or a disjunction of
  two (p = .25), no step repeating a proposition of the step before.
* ``ltl2action-until``: LTL2Action's Until family: a conjunction of 1-2 chains of 1-3 nested
  levels ``!p U (q & (...))``, the innermost ``!p U q``, every proposition distinct.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from fdo.logic.ltl.automaton import AutomatonTask, NotCoSafe, task_of, to_automaton
from fdo.logic.ltl.buchi import BuchiTask, CoSafe, to_buchi
from fdo.logic.ltl.events import vocabulary_of
from fdo.logic.ltl.syntax import LTL, atoms, nnf, parse_ltl
from fdo.logic.ttl.formula import FormulaError
from fdo.logic.ttl.parser import parse

LTL_PREFIX = "ltl:"

DEEPLTL_LETTER: tuple[str, ...] = (
    "F (a & (!b U c)) & F d",
    "(F d) & (!f U (d & F b))",
    "F ((a | c | j) & F b) & F (c & F d) & F k",
    "!a U (b & (!c U (d & (!e U f))))",
    "((a | b | c | d) => F (e & F (f & F g))) U (h & F i)",
)
"""DeepLTL's finite LetterWorld tasks, in its order."""

DEEPLTL_ZONES: tuple[str, ...] = (
    "F (green & (!blue U yellow)) & F magenta",
    "(F blue) & (!blue U (green & F yellow))",
    "F (blue | green) & F yellow & F magenta",
    "!(magenta | yellow) U (blue & F green)",
    "!green U ((blue | magenta) & (!green U yellow))",
    "((green | blue) => (!yellow U magenta)) U yellow",
)
"""DeepLTL's six finite tasks of its PointLtl2 zone world (``fdo/PointLtl2-v0``), in its
order."""

DEEPLTL_LETTER_INFINITE: tuple[str, ...] = (
    "GF a & GF b & GF c & GF d & G (!e & !f)",
    "GF (e & (!a U f))",
)
"""DeepLTL's infinite-horizon LetterWorld tasks (its ``eval_test_tasks_infinite.py``), in its
order: scored by accepting visits within 75 steps."""

DEEPLTL_ZONES_INFINITE: tuple[str, ...] = (
    "GF blue & GF green",
    "GF blue & GF green & GF yellow & G !magenta",
    "FG blue",
    "FG blue & F (yellow & F green)",
    "FG magenta & G !yellow",
    "G ((green | yellow) => F blue) & FG (green | magenta)",
)
"""DeepLTL's six infinite-horizon tasks of its PointLtl2 zone world, in its order: scored by
accepting visits within 1,000 steps."""

DEEPLTL_FLAT: tuple[str, ...] = (
    "F ((red & magenta) & F ((blue & green) & F yellow))",
    "F (orange & (!red U magenta))",
    "(!red U (green & blue & aqua)) & F (orange & (F (red & magenta)))",
    "(((!yellow & !orange) U (green & blue)) & (!green U magenta))",
    "(blue => F magenta) U (yellow | ((green & blue) & F orange))",
)
"""DeepLTL's five finite FlatWorld tasks (``fdo/FlatWorld-v0``), as it writes them, in its
order. Several colours hold at once there, so conjunctions such as ``red & magenta`` can be
met."""

DEEPLTL_FLAT_INFINITE: tuple[str, ...] = (
    "GF (blue & green) & GF (red & magenta)",
    "GF (aqua & blue) & GF red & GF yellow & G !green",
    "GF red & GF yellow & GF orange & G !blue",
)
"""DeepLTL's three infinite-horizon FlatWorld tasks, in the order of its results: scored by
accepting visits within 500 steps."""

TASK_SETS: dict[str, tuple[str, ...]] = {
    "deepltl-letter": tuple(LTL_PREFIX + t for t in DEEPLTL_LETTER),
    "deepltl-zones": tuple(LTL_PREFIX + t for t in DEEPLTL_ZONES),
    "deepltl-letter-infinite": tuple(LTL_PREFIX + t for t in DEEPLTL_LETTER_INFINITE),
    "deepltl-zones-infinite": tuple(LTL_PREFIX + t for t in DEEPLTL_ZONES_INFINITE),
    "deepltl-flat": tuple(LTL_PREFIX + t for t in DEEPLTL_FLAT),
    "deepltl-flat-infinite": tuple(LTL_PREFIX + t for t in DEEPLTL_FLAT_INFINITE),
}
"""Named fixed sets of tasks (task text, ``ltl:`` marking LTL)."""


def is_ltl(text: str) -> bool:
    return isinstance(text, str) and text.lstrip().startswith(LTL_PREFIX)


def parse_task(text: str, propositions: Iterable[str] | None = None, single_event: bool = True):
    """A task from text: LTL after the prefix ``ltl:`` (an `AutomatonTask` over the events of
    ``propositions``, default the ones it mentions; ``TRUE`` if it holds before any step), else
    TTL (`fdo.logic.parse`). LTL that no finite trace satisfies for good, or whose automaton is
    too big, is refused with a `FormulaError` saying why; LTL naming a proposition outside
    ``propositions`` raises ``ValueError``. ``single_event``: the world's steps hold at most
    one proposition (the grid and zone worlds; False for FlatWorld, whose circles overlap):
    the automaton's events are then the single propositions, else every subset."""
    if not is_ltl(text):
        return parse(text)
    formula = ltl_of(text)
    vocabulary = None if propositions is None else tuple(propositions)
    release = _has_release(nnf(formula))
    cosafe = formula
    if release:  # G, R, W: it may never end; Spot tells (docs/logic.md)
        try:
            return infinite_task(formula, vocabulary, single_event=single_event)
        except CoSafe as guarantee:  # every satisfying trace has a good prefix: a finite task,
            cosafe = guarantee.formula  # of Spot's simplification (no G, R, W left)
    try:
        automaton = to_automaton(cosafe, vocabulary, single_event)
    except NotCoSafe:
        if not release:  # U, F, X only: no good prefix means no satisfying trace
            raise FormulaError(f"{str(formula)!r} can never be satisfied") from None
        # a guarantee that progression does not see as one (G F true): Spot's automaton
        return infinite_task(formula, vocabulary, finite_ok=False, single_event=single_event)
    return task_of(automaton, automaton.initial)


def infinite_task(
    formula: LTL,
    vocabulary: tuple[str, ...] | None = None,
    finite_ok: bool = True,
    single_event: bool = True,
) -> BuchiTask:
    """The infinite-horizon task of ``formula`` (`fdo.logic.ltl.buchi`) at its start."""
    vocabulary = vocabulary_of(atoms(formula), vocabulary)
    automaton = to_buchi(formula, vocabulary, single_event, finite_ok)
    return BuchiTask(automaton, frozenset((automaton.initial,)))


def _has_release(f: LTL) -> bool:
    """Whether the NNF formula ``f`` has a G / R / W obligation (one that may never end)."""
    return f.op == "R" or any(isinstance(a, LTL) and _has_release(a) for a in f.args)


def ltl_of(text: str) -> LTL:
    """The LTL formula of ``ltl:`` text; a `FormulaError`'s position counts the prefix."""
    body = text.lstrip()[len(LTL_PREFIX) :]
    try:
        return parse_ltl(body)
    except FormulaError as err:
        offset = len(text) - len(body)  # positions into the whole text, prefix included
        raise FormulaError(err.message, err.position + offset, text) from None


# ----------------------------------------------------------------- LTL2Action's families


def _ltl(text: str, props: Sequence[str]) -> AutomatonTask:
    task = parse_task(LTL_PREFIX + text, props)
    assert isinstance(task, AutomatonTask), text
    return task


def sample_ltl2action_eventually(
    rng: np.random.Generator,
    propositions: Iterable[str],
    conjuncts: tuple[int, int] = (1, 4),
    steps: tuple[int, int] = (1, 5),
    p_or: float = 0.25,
) -> AutomatonTask:
    """LTL2Action's Eventually task (module docstring)."""
    props = tuple(propositions)
    if len(props) < 3:
        raise ValueError("ltl2action-eventually needs at least 3 propositions")
    parts = []
    for _ in range(int(rng.integers(conjuncts[0], conjuncts[1] + 1))):
        n, prev, chain = int(rng.integers(steps[0], steps[1] + 1)), set(), []
        for _ in range(n):
            width = 2 if rng.random() < p_or else 1
            pool = [p for p in props if p not in prev]
            pick = [pool[int(i)] for i in rng.choice(len(pool), size=width, replace=False)]
            chain.append(pick[0] if width == 1 else f"({pick[0]} | {pick[1]})")
            prev = set(pick)
        text = chain[-1]
        for step in reversed(chain[:-1]):
            text = f"({step} & F {text})"
        parts.append(f"F {text}")
    return _ltl(" & ".join(parts), props)


def sample_ltl2action_until(
    rng: np.random.Generator,
    propositions: Iterable[str],
    conjuncts: tuple[int, int] = (1, 2),
    levels: tuple[int, int] = (1, 3),
) -> AutomatonTask:
    """LTL2Action's Until task (module docstring)."""
    props = tuple(propositions)
    n_conj = int(rng.integers(conjuncts[0], conjuncts[1] + 1))
    depths = [int(rng.integers(levels[0], levels[1] + 1)) for _ in range(n_conj)]
    need = 2 * sum(depths)
    if need > len(props):
        raise ValueError(
            f"ltl2action-until drew {need} distinct propositions, the world has {len(props)}"
        )
    drawn = [props[int(i)] for i in rng.choice(len(props), size=need, replace=False)]
    parts, k = [], 0
    for d in depths:
        text = f"!{drawn[k]} U {drawn[k + 1]}"
        k += 2
        for _ in range(d - 1):
            text = f"!{drawn[k]} U ({drawn[k + 1]} & ({text}))"
            k += 2
        parts.append(f"({text})")
    return _ltl(" & ".join(parts), props)


LTL_FAMILIES = {
    "ltl2action-eventually": sample_ltl2action_eventually,
    "ltl2action-until": sample_ltl2action_until,
}


__all__ = [
    "DEEPLTL_FLAT",
    "DEEPLTL_FLAT_INFINITE",
    "DEEPLTL_LETTER",
    "DEEPLTL_LETTER_INFINITE",
    "DEEPLTL_ZONES_INFINITE",
    "DEEPLTL_ZONES",
    "LTL_FAMILIES",
    "LTL_PREFIX",
    "TASK_SETS",
    "is_ltl",
    "ltl_of",
    "parse_task",
    "sample_ltl2action_eventually",
    "sample_ltl2action_until",
]
