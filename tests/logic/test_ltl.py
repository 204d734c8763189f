"""The LTL parser: precedence, aliases, printing that parses back, and errors with positions."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fdo.logic import FormulaError, parse_ltl, parse_task
from fdo.logic.ltl.syntax import LTL, MAX_LTL_DEPTH, ap, nnf


def a(name):
    return ap(name)


def L(op, *args):
    return LTL(op, tuple(args))


@pytest.mark.parametrize(
    "text, expected",
    [
        ("!a U b & F c", L("&", L("U", L("!", a("a")), a("b")), L("F", a("c")))),
        ("a -> b | c", L("->", a("a"), L("|", a("b"), a("c")))),
        ("a -> b -> c", L("->", a("a"), L("->", a("b"), a("c")))),
        ("a -> b <-> c", L("->", a("a"), L("<->", a("b"), a("c")))),  # Spot's reading
        ("a <-> b -> c", L("<->", a("a"), L("->", a("b"), a("c")))),
        ("(a -> b) <-> c", L("<->", L("->", a("a"), a("b")), a("c"))),
        ("a U b U c", L("U", a("a"), L("U", a("b"), a("c")))),
        ("a | b & c", L("|", a("a"), L("&", a("b"), a("c")))),
        ("a & b | c <-> d", L("<->", L("|", L("&", a("a"), a("b")), a("c")), a("d"))),
        ("F a U b", L("U", L("F", a("a")), a("b"))),
        ("GFa", L("G", L("F", a("a")))),
        ("X X a", L("X", L("X", a("a")))),
        ("a W b R c", L("W", a("a"), L("R", a("b"), a("c")))),
        ("a => b", L("->", a("a"), a("b"))),
        ("a <=> b", L("<->", a("a"), a("b"))),
        ("¬a ∧ b ∨ c", L("|", L("&", L("!", a("a")), a("b")), a("c"))),
        ("a && b || c", L("|", L("&", a("a"), a("b")), a("c"))),
        ("true U wood_2", L("U", L("true"), a("wood_2"))),
    ],
)
def test_precedence_and_aliases(text, expected):
    assert parse_ltl(text) == expected


@pytest.mark.parametrize(
    "text, position",
    [("a &", 3), ("(a", 2), ("a b", 2), ("A", 0), ("F", 1), ("a U", 3), ("", 0), ("a $ b", 2)],
)
def test_errors_name_the_position(text, position):
    with pytest.raises(FormulaError) as err:
        parse_ltl(text)
    assert err.value.position == position


def test_ltl_prefix_positions_count_the_prefix():
    with pytest.raises(FormulaError) as err:
        parse_task("ltl:F (a & ")
    assert err.value.position == len("ltl:F (a & ")
    assert err.value.text == "ltl:F (a & "


def test_nesting_limit_is_a_formula_error_not_a_recursion_error():
    deep = "(" * (MAX_LTL_DEPTH + 1) + "a" + ")" * (MAX_LTL_DEPTH + 1)
    with pytest.raises(FormulaError, match="MAX_LTL_DEPTH"):
        parse_ltl(deep)
    with pytest.raises(FormulaError, match="MAX_LTL_DEPTH"):
        parse_ltl("!" * 500 + "a")
    assert parse_ltl("(" * 20 + "a" + ")" * 20) == a("a")


names = st.sampled_from(["a", "b", "c"])
ltl_formulas = st.recursive(
    st.one_of(names.map(ap), st.sampled_from([L("true"), L("false")])),
    lambda kids: st.one_of(
        st.tuples(st.sampled_from(["!", "X", "F", "G"]), kids).map(lambda t: L(t[0], t[1])),
        st.tuples(st.sampled_from(["&", "|", "->", "<->", "U", "R", "W"]), kids, kids).map(
            lambda t: L(t[0], t[1], t[2])
        ),
    ),
    max_leaves=8,
)


@settings(max_examples=300, deadline=None)
@given(ltl_formulas)
def test_printing_parses_back(formula):
    assert parse_ltl(str(formula)) == formula


@settings(max_examples=200, deadline=None)
@given(ltl_formulas)
def test_nnf_has_negation_on_atoms_only(formula):
    def ops(f):
        yield f.op
        if f.op not in ("ap", "nap"):
            for x in f.args:
                yield from ops(x)

    assert set(ops(nnf(formula))) <= {"ap", "nap", "true", "false", "&", "|", "X", "U", "R"}


def _bracketed(f: LTL) -> str:
    """Text with every operator bracketed: one reading in any grammar."""
    if f.op == "ap":
        return f.args[0]
    if f.op in ("true", "false"):
        return f.op
    if f.op in ("!", "X", "F", "G"):
        return f"({f.op} {_bracketed(f.args[0])})"
    return "(" + f" {f.op} ".join(_bracketed(x) for x in f.args) + ")"


def _loose(f: LTL, rng) -> str:
    """Text of ``f`` where each operand is bracketed only sometimes, so that the reader's
    precedence and associativity decide what most of it means."""

    def part(x):
        text = _loose(x, rng)
        return f"({text})" if x.op not in ("ap", "true", "false") and rng.random() < 0.3 else text

    if f.op in ("ap", "true", "false"):
        return _bracketed(f)
    if f.op in ("!", "X", "F", "G"):
        return f"{f.op} {part(f.args[0])}"
    return f" {f.op} ".join(part(x) for x in f.args)


def _random_ltl(rng, depth: int) -> LTL:
    if depth == 0 or rng.random() < 0.25:
        return ap(rng.choice(["a", "b", "c", "d"])) if rng.random() < 0.9 else L("true")
    if rng.random() < 0.3:
        return L(rng.choice(["!", "X", "F", "G"]), _random_ltl(rng, depth - 1))
    op = rng.choice(["&", "|", "->", "<->", "U", "R", "W"])
    return L(op, _random_ltl(rng, depth - 1), _random_ltl(rng, depth - 1))


def test_the_parser_reads_what_spot_reads():
    """3,000 random texts over every operator, most of their brackets left out: the formula this
    parser reads is the one Spot reads (compared as Spot formulas, so Spot's own rewriting of
    trivial identities applies to both)."""
    import random

    spot = pytest.importorskip("spot")
    rng = random.Random(0)
    for _ in range(3000):
        text = _loose(_random_ltl(rng, 4), rng)
        ours = spot.formula(_bracketed(parse_ltl(text)))
        assert ours == spot.formula(text), (text, str(ours), str(spot.formula(text)))
