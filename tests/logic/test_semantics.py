"""satisfies() on hand-checked traces, and against flloat's LTLf semantics."""

from __future__ import annotations

import pytest
from flloat.parser.ltlf import LTLfParser
from hypothesis import given, settings

from fdo.logic import FALSE, TRUE, parse, satisfies, to_ltlf

from .strategies import ALPHABET, formulas, traces


@pytest.mark.parametrize(
    ("text", "trace", "expected"),
    [
        ("a", [{"b"}, {"a"}], True),
        ("a", [set(), {"b"}], False),
        ("!a", [{"a"}], False),
        ("!a", [set()], False),
        ("!a", [{"a", "b"}], True),
        ("a ; a", [{"a"}], False),  # one event cannot serve both halves
        ("a ; a", [{"a"}, {"a"}], True),
        ("!a U b", [{"a", "b"}], True),
        ("!a U b", [{"a"}, {"b"}], False),
        ("!a U b", [set(), {"c"}, {"b"}], True),
        ("a ; (!d U e)", [{"a"}, {"d"}, {"a"}, {"e"}], True),  # the second a is the one
        ("a ; (!d U e)", [{"a"}, {"d"}, {"e"}], False),
        ("a ; (b | c) ; (d | e)", [{"a"}, {"c"}, {"e"}], True),
        ("(a ; b) | c", [{"b"}, {"a"}], False),
    ],
)
def test_hand_checked_traces(text, trace, expected):
    assert satisfies(parse(text), trace) is expected


def test_constants():
    assert satisfies(TRUE, []) and satisfies(TRUE, [{"a"}])
    assert not satisfies(FALSE, [{"a"}])
    assert not satisfies(parse("a"), [])


def test_satisfaction_survives_extension():
    f = parse("(!a U (b | c)) ; e")
    assert satisfies(f, [{"b"}, {"e"}])
    assert satisfies(f, [{"b"}, {"e"}, {"a"}])


_flloat = LTLfParser()


@settings(max_examples=100, deadline=None)
@given(formulas, traces(max_size=5, min_size=1))
def test_agrees_with_flloat(formula, trace):
    ltlf = _flloat(to_ltlf(formula, ALPHABET))
    interpretation = [{p: p in step for p in ALPHABET} for step in trace]
    assert satisfies(formula, trace) == ltlf.truth(interpretation, 0)


def test_ltlf_text_of_a_negated_literal():
    assert to_ltlf(parse("!a"), ["a", "b", "c"]) == "(F (b | c))"
    assert to_ltlf(parse("!a"), []) == "(F false)"
    assert to_ltlf(parse("!a U b ; c"), "abc") == "(!a U (b & X((F c))))"
