"""Progression: exact against satisfies(), simplified, bounded; subsumption; unsafe symbols."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fdo.logic import (
    FALSE,
    TRUE,
    decompose,
    implies,
    parse,
    progress,
    satisfies,
    seq,
    size,
    unsafe_symbols,
)

from .strategies import (
    ALPHABET,
    all_traces,
    formulas,
    formulas_and_constants,
    step_sets,
    traces,
    witness,
)


@settings(max_examples=200, deadline=None)
@given(formulas_and_constants, traces(max_size=7))
def test_progression_is_exact(formula, trace):
    current, reached = formula, formula == TRUE
    for k, step in enumerate(trace):
        # one step is exact: what is left must be satisfied by the rest, and only by it
        assert satisfies(current, trace[k:]) == satisfies(progress(current, step), trace[k + 1 :])
        current = progress(current, step)
        reached |= current == TRUE
        assert satisfies(formula, trace[: k + 1]) == reached
    assert satisfies(formula, trace) == reached


@settings(max_examples=100, deadline=None)
@given(formulas, st.lists(step_sets, min_size=300, max_size=300))
def test_size_stays_bounded_along_long_traces(formula, trace):
    bound = size(formula) ** 2 + 1
    current = formula
    for step in trace:
        current = progress(current, step)
        assert size(current) <= bound


def test_wood_diamond_ax_drops_the_subsumed_wait():
    # (diamond ; ax) | (wood ; diamond ; ax): every trace satisfying the second option contains
    # a diamond and then an ax, so satisfies the first; the choice is the first option.
    assert progress(parse("wood ; diamond ; ax"), {"wood"}) == parse("diamond ; ax")
    assert progress(parse("wood ; diamond ; ax"), {"diamond"}) == parse("wood ; diamond ; ax")


def test_progression_keeps_both_readings_of_a_reach_before_an_until():
    task = parse("a ; (!d U e)")
    after_a = progress(task, {"a"})
    assert after_a == parse("(!d U e) | (a ; (!d U e))")
    assert progress(after_a, {"a"}) == after_a
    assert progress(after_a, {"d"}) == task  # d broke the until; a later a restarts it
    assert progress(after_a, {"e"}) == TRUE
    assert progress(parse("!d U e"), {"d"}) == FALSE


def test_progression_of_the_paper_examples():
    task = parse("a ; (b | c) ; (d | e)")
    assert progress(task, {"a"}) == parse("(b | c) ; (d | e)")
    rec = parse("(!a U (b | c)) ; e ; (!f U g)")
    # waiting for another b or c is subsumed: e ; (!f U g) still has to follow it
    assert progress(rec, {"c"}) == parse("e ; (!f U g)")
    assert progress(rec, {"a"}) == FALSE
    assert progress(progress(progress(rec, {"b"}), {"e"}), {"g"}) == TRUE


def test_symbols_may_be_any_iterable_but_not_a_string():
    task = parse("a ; b")
    assert progress(task, ["a"]) == progress(task, {"a"}) == progress(task, frozenset("a"))
    with pytest.raises(TypeError):
        progress(task, "a")


def test_constants_are_fixed_points():
    assert progress(TRUE, {"a"}) == TRUE
    assert progress(FALSE, set()) == FALSE


@pytest.mark.parametrize(
    ("phi", "psi", "expected"),
    [
        ("a ; b ; c", "b ; c", True),
        ("a ; b ; c", "a ; c", True),
        ("a ; b", "a", True),
        ("a", "a | b", True),
        ("b", "!a", True),
        ("!a U b", "b", True),
        ("(!a U b) ; c", "b ; c", True),
        ("d ; (!d U e)", "!d U e", False),  # waiting for d first makes the until start later
        ("a ; (!d U e)", "(!d U e)", False),
        ("!a", "b", False),
        ("b ; c", "a ; b ; c", False),
        ("b U c", "!a U c", False),
    ],
)
def test_implies_examples(phi, psi, expected):
    assert implies(parse(phi), parse(psi)) is expected


SHORT_TRACES = list(all_traces(2))


@settings(max_examples=200, deadline=None)
@given(
    formulas,
    formulas,
    st.sampled_from(("phi", "phi;psi", "psi;phi", "phi;psi;phi")),
    st.lists(traces(max_size=6), max_size=20),
)
def test_implies_is_sound(x, y, shape, extra_traces):
    phi = {"phi": x, "phi;psi": seq(x, y), "psi;phi": seq(y, x), "phi;psi;phi": seq(x, y, x)}[shape]
    if implies(phi, y):
        for trace in SHORT_TRACES + extra_traces:
            assert not satisfies(phi, trace) or satisfies(y, trace)


def test_unsafe_symbols_examples():
    assert unsafe_symbols(parse("!a U b"), ALPHABET) == {"a"}
    assert unsafe_symbols(parse("(!a U b) ; (!c U a)"), ALPHABET) == {"a"}
    assert unsafe_symbols(parse("a ; (!d U e)"), "ade") == set()
    assert unsafe_symbols(progress(parse("(!d U e) ; a"), {"b"}), "abde") == {"d"}
    assert unsafe_symbols(TRUE, ALPHABET) == set()
    assert unsafe_symbols(FALSE, ALPHABET) == set(ALPHABET)


@settings(max_examples=100, deadline=None)
@given(formulas)
def test_unsafe_means_no_continuation_satisfies(formula):
    unsafe = unsafe_symbols(formula, ALPHABET)
    for q in ALPHABET:
        if q in unsafe:
            assert not any(satisfies(formula, [{q}, *t]) for t in SHORT_TRACES)
        else:
            rest = decompose(progress(formula, {q}))
            assert rest and satisfies(formula, [{q}, *witness(rest[0])])
