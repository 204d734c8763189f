"""Random tasks of Appendices A.3 and A.6 and random subgoal sequences for training.

All randomness comes from the ``numpy.random.Generator`` passed first, and propositions are sorted
before drawing, so a seed gives the same tasks whatever order (or set) the names come in. Every
sampled task is satisfiable: the trace that reaches its subgoals one per step satisfies it.
Ranges ``(lo, hi)`` are inclusive; an ``int`` fixes the value.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np

from fdo.logic.ltl.tasks import LTL_FAMILIES, TASK_SETS, parse_task
from fdo.logic.ttl.formula import Formula, Literal, Reach, Until, any_of, choice, seq

Count = int | tuple[int, int]

P_NEGATED = 0.2
"""Default probability that a DNF literal or training subgoal is negated (``!e``): the paper's
example ``(a ; b ; !e) | (c ; d)`` has one negated literal in five."""


def _count(rng: np.random.Generator, spec: Count, what: str) -> int:
    lo, hi = (spec, spec) if isinstance(spec, int) else spec
    if not 1 <= lo <= hi:
        raise ValueError(f"{what} must be an int >= 1 or a range (lo, hi) with 1 <= lo <= hi")
    return int(rng.integers(lo, hi + 1))


def _vocabulary(propositions: Iterable[str]) -> list[str]:
    names = sorted(set(propositions))
    if len(names) < 2:
        raise ValueError(f"sampling needs at least two propositions, got {names}")
    return names


def _pick(rng: np.random.Generator, names: list[str]) -> str:
    return names[int(rng.integers(len(names)))]


def sample_sequence(
    rng: np.random.Generator,
    propositions: Iterable[str],
    length: Count,
    p_negated: float = P_NEGATED,
) -> list[Literal]:
    """A subgoal sequence for training: ``length`` literals, no two consecutive ones equal."""
    names = _vocabulary(propositions)
    out: list[Literal] = []
    for _ in range(_count(rng, length, "length")):
        negated = bool(rng.random() < p_negated)
        previous = out[-1] if out else None
        candidates = [n for n in names if previous is None or Literal(n, negated) != previous]
        out.append(Literal(_pick(rng, candidates), negated))
    return out


def sample_dnf(
    rng: np.random.Generator,
    propositions: Iterable[str],
    n_terms: Count = (3, 5),
    term_length: Count = (1, 5),
    p_negated: float = P_NEGATED,
) -> Formula:
    """A DNF task ``term | term | …`` (A.3), e.g. ``(a ; b ; !e) | (c ; d)``.

    Each term is a sequence of ``term_length`` literals, positive or (with ``p_negated``)
    negated, over propositions that differ from the previous one in the term. Terms are
    distinct, so the task has exactly ``n_terms`` subgoal sequences.
    """
    names = _vocabulary(propositions)
    wanted = _count(rng, n_terms, "n_terms")
    terms: dict[tuple[Literal, ...], None] = {}
    for _ in range(100 * wanted):
        if len(terms) == wanted:
            break
        term: list[Literal] = []
        for _ in range(_count(rng, term_length, "term_length")):
            others = [n for n in names if not term or n != term[-1].name]
            term.append(Literal(_pick(rng, others), bool(rng.random() < p_negated)))
        terms[tuple(term)] = None
    else:
        raise ValueError(f"could not draw {wanted} distinct terms over {names}")
    return choice(*(seq(*t) for t in terms))


def sample_recursive(
    rng: np.random.Generator,
    propositions: Iterable[str],
    depth: Count = (3, 5),
    p_until: float = 0.5,
    p_disjunction: float = 0.3,
) -> Formula:
    """A "recursive" task (A.3), e.g. ``(!a U (b | c)) ; e ; (!f U g)``.

    Reconstructed from the paper's garbled grammar as a sequence of ``depth`` steps (so that the
    depth of the task, its shortest subgoal sequence, is ``depth``). A step reaches one goal, or
    with ``p_disjunction`` either of two; with ``p_until`` it must avoid a proposition ``s`` on
    the way, ``!s U goals``, where ``s`` is never one of the step's goals.
    """
    names = _vocabulary(propositions)
    steps: list[Formula] = []
    for _ in range(_count(rng, depth, "depth")):
        n_goals = 2 if rng.random() < p_disjunction else 1
        picked = rng.choice(len(names), size=n_goals, replace=False)
        goals = [names[int(i)] for i in sorted(picked)]
        goal = any_of(*(Literal(g) for g in goals))
        others = [n for n in names if n not in goals]
        if others and rng.random() < p_until:
            steps.append(Until(Literal(_pick(rng, others), negated=True), goal))
        else:
            steps.append(Reach(goal))
    return seq(*steps)


def sample_long_horizon(
    rng: np.random.Generator,
    propositions: Iterable[str],
    depth: int,
    n_terms: int = 3,
) -> Formula:
    """A long-horizon task (A.6): a DNF of ``n_terms`` conjunctions of depth ``depth``.

    "A DNF task consisting of 3 conjunctions with the depth of d, where every letter is randomly
    generated without repetition": each term is a sequence of exactly ``depth`` positive letters,
    no letter twice within a term (letters may recur across terms), and the terms are distinct,
    so the task has exactly ``n_terms`` subgoal sequences, all of length ``depth``, and its depth
    is ``depth``. Needs ``depth <= len(propositions)`` and at least ``n_terms`` possible terms.
    """
    names = _vocabulary(propositions)
    if isinstance(depth, bool) or not isinstance(depth, int) or depth < 1:
        raise ValueError(f"depth must be an int >= 1, got {depth!r}")
    if isinstance(n_terms, bool) or not isinstance(n_terms, int) or n_terms < 1:
        raise ValueError(f"n_terms must be an int >= 1, got {n_terms!r}")
    if depth > len(names):
        raise ValueError(
            f"depth {depth} needs at least {depth} propositions (no letter repeats within a "
            f"term), but there are {len(names)}: {', '.join(names)}"
        )
    possible = math.perm(len(names), depth)
    if possible < n_terms:
        raise ValueError(
            f"only {possible} distinct terms of depth {depth} over {len(names)} propositions, "
            f"fewer than n_terms={n_terms}"
        )
    terms: dict[tuple[str, ...], None] = {}  # insertion-ordered set
    for _ in range(100 * n_terms):
        picked = rng.choice(len(names), size=depth, replace=False)
        terms[tuple(names[int(i)] for i in picked)] = None
        if len(terms) == n_terms:
            break
    if len(terms) < n_terms:  # only when ``possible`` is barely above n_terms, and then rarely
        raise ValueError(f"could not draw {n_terms} distinct terms of depth {depth} over {names}")
    return choice(*(seq(*(Literal(n) for n in t)) for t in terms))


def is_family(spec: str) -> bool:
    """Whether ``spec`` names a task family rather than a formula (it may still be malformed,
    e.g. ``long:x``; ``family_sampler`` says why)."""
    return (
        spec in ("dnf", "recursive")
        or spec.startswith("long:")
        or spec in LTL_FAMILIES
        or spec in TASK_SETS
    )


def family_sampler(
    spec: str, single_event: bool = True
) -> Callable[[np.random.Generator, Iterable[str]], Formula]:
    """The sampler ``(rng, propositions) -> Formula`` of a task family spec.

    ``dnf`` and ``recursive`` are the A.3 families with their default ranges; ``long:D`` is A.6's
    ``sample_long_horizon`` of depth ``D`` with 3 terms; ``ltl2action-eventually`` and
    ``ltl2action-until`` LTL2Action's LTL families; a named task set (``deepltl-letter``) one
    of its tasks, uniformly (LTL read with ``single_event``: False in a world whose steps may
    hold several propositions, `fdo.logic.parse_task`). Raises ``ValueError`` on any other spec.
    Whether the propositions suffice (``D`` of them for ``long:D``) is checked when drawing.
    """
    if spec in LTL_FAMILIES:
        return LTL_FAMILIES[spec]
    if spec in TASK_SETS:
        texts = TASK_SETS[spec]
        return lambda rng, props: parse_task(
            texts[int(rng.integers(len(texts)))], props, single_event=single_event
        )
    if spec == "dnf":
        return lambda rng, props: sample_dnf(rng, props)
    if spec == "recursive":
        return lambda rng, props: sample_recursive(rng, props)
    if spec.startswith("long:"):
        text = spec.removeprefix("long:")
        if not (text.isascii() and text.isdigit()) or int(text) < 1:
            raise ValueError(
                f"bad task family {spec!r}: long:D needs a depth D that is an integer >= 1, "
                f"e.g. long:6"
            )
        d = int(text)
        return lambda rng, props: sample_long_horizon(rng, props, d)
    known = ", ".join(repr(k) for k in (*LTL_FAMILIES, *TASK_SETS))
    raise ValueError(
        f"unknown task family {spec!r}: use 'dnf', 'recursive', 'long:D' (D >= 1) or {known}"
    )
