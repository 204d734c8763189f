"""The text form: precedence, Unicode, constants and errors at the right position."""

from __future__ import annotations

import pytest

from fdo.logic import (
    FALSE,
    TRUE,
    AnyOf,
    FormulaError,
    Literal,
    Reach,
    Until,
    choice,
    parse,
    seq,
)

A, B, C, D = (Literal(n) for n in "abcd")


def neg(name: str) -> Literal:
    return Literal(name, negated=True)


def test_contract_examples_parse():
    assert parse("a ; (b | c) ; (d | e)") == seq(A, AnyOf((B, C)), AnyOf((D, Literal("e"))))
    assert parse("(a ; b ; !e) | (c ; d)") == choice(seq(A, B, neg("e")), seq(C, D))
    assert parse("(!a U (b | c)) ; e ; (!f U g)") == seq(
        Until(neg("a"), AnyOf((B, C))), Literal("e"), Until(neg("f"), Literal("g"))
    )
    assert parse("wood ; diamond ; ax") == seq(Literal("wood"), Literal("diamond"), Literal("ax"))


def test_precedence_not_until_sequence_choice():
    assert parse("!a U b ; c | d") == choice(seq(Until(neg("a"), B), C), D)
    assert parse("a ; b | c ; d") == choice(seq(A, B), seq(C, D))
    assert parse("a ; (b | c ; d)") == seq(A, choice(B, seq(C, D)))
    assert parse("(a | b) U c") == Until(AnyOf((A, B)), C)
    assert parse("((a))") == Reach(A)


def test_unicode_forms():
    assert parse("¬a 𝒰 (b ∨ c) ; d ∪ e") == parse("!a U (b | c) ; d | e")


def test_constants_stand_alone():
    assert parse(" true ") == TRUE
    assert parse("false") == FALSE
    assert str(TRUE) == "true" and str(FALSE) == "false"


@pytest.mark.parametrize(
    ("text", "position", "fragment"),
    [
        ("", 0, "end of the text"),
        ("   ", 3, "end of the text"),
        ("(a ; b", 6, "expected ')'"),
        ("((a)", 4, "expected ')'"),
        ("a ; b)", 5, "unbalanced ')'"),
        ("a ; ()", 5, "found ')'"),
        ("(a ; b) U c", 0, "left operand of 'U'"),
        ("a U (b ; c)", 4, "right operand of 'U'"),
        ("a ; (!a U b) U c", 4, "left operand of 'U'"),
        ("a U b U c", 6, "cannot be chained"),
        ("a & b", 2, "unexpected character '&'"),
        ("a ; B", 4, "unexpected character 'B'"),
        ("a ; U", 4, "'U' is the until operator"),
        ("U ; a", 0, "'U' is the until operator"),
        ("!(a)", 1, "after '!'"),
        ("!!a", 1, "after '!'"),
        ("a ; true", 4, "constant"),
        ("a b", 2, "expected ';', '|'"),
        ("a ;", 3, "end of the text"),
    ],
)
def test_malformed_text_names_the_position(text, position, fragment):
    with pytest.raises(FormulaError) as caught:
        parse(text)
    error = caught.value
    assert isinstance(error, ValueError)
    assert error.position == position
    assert error.text == text
    assert fragment in str(error)
    assert f"position {position}" in str(error)
