"""Hypothesis strategies for formulas and traces over the alphabet {a, b, c}."""

from __future__ import annotations

from itertools import combinations, product

from hypothesis import strategies as st

from fdo.logic import FALSE, TRUE, Literal, Reach, Until, any_of, choice, seq

ALPHABET = ("a", "b", "c")

literals = st.builds(Literal, st.sampled_from(ALPHABET), st.booleans())
literal_likes = st.one_of(
    literals, st.lists(literals, min_size=2, max_size=3).map(lambda ls: any_of(*ls))
)
steps = st.one_of(
    st.builds(Reach, literal_likes),
    st.builds(Until, literal_likes, literal_likes),
)
formulas = st.recursive(
    steps,
    lambda children: st.one_of(
        st.lists(children, min_size=2, max_size=3).map(lambda fs: seq(*fs)),
        st.lists(children, min_size=2, max_size=3).map(lambda fs: choice(*fs)),
    ),
    max_leaves=6,
)
formulas_and_constants = st.one_of(formulas, st.sampled_from((TRUE, FALSE)))

STEP_SETS = (frozenset(),) + tuple(frozenset(c) for k in (1, 2) for c in combinations(ALPHABET, k))
"""What one step may hold: nothing, or one or two propositions."""

step_sets = st.sampled_from(STEP_SETS)


def traces(max_size: int = 6, min_size: int = 0) -> st.SearchStrategy[list[frozenset[str]]]:
    return st.lists(step_sets, min_size=min_size, max_size=max_size)


def all_traces(max_length: int):
    """Every trace up to ``max_length`` steps over :data:`STEP_SETS` (brute force)."""
    for length in range(max_length + 1):
        yield from (list(t) for t in product(STEP_SETS, repeat=length))


SPARE = "z"
"""A proposition outside :data:`ALPHABET`: reaching it reaches every ``!p`` and nothing else."""


def witness(sequence) -> list[frozenset[str]]:
    """The trace that reaches the subgoals of ``sequence`` in order, one per step, and nothing
    else: ``a`` by ``{a}``, ``!a`` by ``{z}``."""
    return [frozenset({SPARE if lit.negated else lit.name}) for lit in sequence]
