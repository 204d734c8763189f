"""Formula values: the reached/held table, normal form, printing."""

from __future__ import annotations

import dataclasses
import pickle

import pytest
from hypothesis import given, settings

from fdo.logic import (
    FALSE,
    TRUE,
    AnyOf,
    Choice,
    Literal,
    Reach,
    Sequence,
    Until,
    any_of,
    choice,
    parse,
    propositions,
    seq,
)

from .strategies import formulas_and_constants

A, B, C = Literal("a"), Literal("b"), Literal("c")
NOT_A = Literal("a", negated=True)


@pytest.mark.parametrize(
    ("literal", "symbols", "reached", "held"),
    [
        (A, {"a"}, True, True),
        (A, {"b"}, False, False),
        (A, set(), False, False),
        (NOT_A, {"a"}, False, False),
        (NOT_A, {"a", "b"}, True, False),
        (NOT_A, {"b"}, True, True),
        (NOT_A, set(), False, True),  # an empty step reaches nothing, but keeps away from a
        (AnyOf((A, B)), {"b"}, True, True),
        (AnyOf((NOT_A, B)), set(), False, True),
    ],
)
def test_reached_and_held_follow_the_table(literal, symbols, reached, held):
    assert literal.reached(frozenset(symbols)) is reached
    assert literal.held(frozenset(symbols)) is held


def test_literal_prints_and_rejects_bad_names():
    assert (str(A), str(NOT_A)) == ("a", "!a")
    for bad in ("U", "true", "1a", "", "a-b"):
        with pytest.raises(ValueError):
            Literal(bad)


def test_values_are_frozen_and_hashable():
    f = parse("a ; (b | c)")
    with pytest.raises(dataclasses.FrozenInstanceError):
        f.steps = ()
    assert {f: 1}[parse("a;(c|b)")] == 1


def test_constructors_normalise():
    assert seq(A, seq(B, C)) == seq(seq(A, B), C) == Sequence((Reach(A), Reach(B), Reach(C)))
    assert seq(A) == Reach(A)
    assert seq(TRUE, A, TRUE) == Reach(A)
    assert seq(A, FALSE) == FALSE
    assert seq() == TRUE
    assert choice(A, B) == Reach(AnyOf((A, B))) == choice(B, choice(A, A))
    assert choice(A, FALSE) == Reach(A)
    assert choice(A, TRUE) == TRUE
    assert choice() == FALSE
    assert any_of(A, any_of(B, A)) == AnyOf((A, B))
    assert any_of(A, A) == A


def test_direct_construction_checks_invariants():
    with pytest.raises(ValueError):
        Sequence((Reach(A),))
    with pytest.raises(ValueError):
        Choice((Reach(A), Reach(B)))  # two reach options must be merged
    with pytest.raises(ValueError):
        AnyOf((A,))
    with pytest.raises(TypeError):
        Until(Reach(A), B)


def test_choice_is_ordered_by_printed_form():
    assert str(parse("(c ; d) | (a ; b ; !e)")) == "(a ; b ; !e) | (c ; d)"
    assert str(choice(seq(C, A), Until(NOT_A, B))) == "(!a U b) | (c ; a)"


def test_propositions():
    assert propositions(parse("(!a U (b | c)) ; e ; (!f U g)")) == set("abcefg")
    assert propositions(TRUE) == frozenset()


@settings(max_examples=200, deadline=None)
@given(formulas_and_constants)
def test_printing_round_trips(formula):
    assert parse(str(formula)) == formula


def test_values_pickle():
    f = parse("(!a U (b | c)) ; e ; (!f U g) | (a ; !b)")
    assert pickle.loads(pickle.dumps(f)) == f
    assert pickle.loads(pickle.dumps(TRUE)) == TRUE
