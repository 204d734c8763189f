"""Formulas of any size: long flat chains work, deep nesting is a FormulaError, never a crash."""

from __future__ import annotations

import pickle
import sys

import numpy as np
import pytest
import typer
from hypothesis import given, settings
from typer.testing import CliRunner

from fdo.logic import (
    FALSE,
    MAX_NESTING,
    TRUE,
    Choice,
    FormulaError,
    Literal,
    Reach,
    Sequence,
    choice,
    clear_caches,
    decompose,
    depth,
    implies,
    nesting,
    parse,
    progress,
    propositions,
    sample_long_horizon,
    satisfies,
    seq,
    simplify,
    size,
    to_ltlf,
    unsafe_symbols,
)

from .strategies import formulas, step_sets

A, B = Literal("a"), Literal("b")


def nested_text(levels: int) -> str:
    """``a ; (b | a ; (b | … a ; b))``: sequences nested ``levels`` deep."""
    text = "a ; b"
    for _ in range(levels - 1):
        text = f"a ; (b | {text})"
    return text


def nested_formula(levels: int):
    """The same formula built in code, from the inside out."""
    formula = seq(A, B)
    for _ in range(levels - 1):
        formula = seq(A, choice(B, formula))
    return formula


def test_deep_parentheses_parse():
    assert parse("(" * 300 + "a" + ")" * 300) == Reach(A)
    assert parse("(" * 10_000 + "a ; b" + ")" * 10_000) == seq(A, B)
    with pytest.raises(FormulaError, match="expected '\\)' to close") as caught:
        parse("(" * 300 + "a" + ")" * 299)
    assert caught.value.position == 600


def test_deep_negation():
    assert parse("(" * 300 + "!a" + ")" * 300) == Reach(Literal("a", negated=True))
    with pytest.raises(FormulaError, match="after '!'") as caught:
        parse("!" * 300 + "a")
    assert caught.value.position == 1


def test_deep_nested_sequence_is_a_flat_chain():
    formula = parse("(a ; " * 300 + "b" + ")" * 300)
    assert isinstance(formula, Sequence) and len(formula.steps) == 301
    assert formula == seq(*[A] * 300, B) and nesting(formula) == 1
    assert decompose(formula) == [[A] * 300 + [B]]


@pytest.mark.parametrize("n", [300, 10_000])
def test_long_sequence_chain(n):
    formula = parse(" ; ".join(["a", "b"] * (n // 2)))
    assert len(formula.steps) == n and depth(formula) == n and nesting(formula) == 1
    assert parse(str(formula)) == formula
    rest = progress(formula, {"a"})  # both "that a was the first" and "a later a" stay open
    assert rest == seq(*[B, A] * (n // 2 - 1), B)  # the second implies the first: dropped
    assert progress(formula, set()) == formula
    assert unsafe_symbols(formula, "ab") == set()


@pytest.mark.parametrize("n", [300, 10_000])
def test_long_choice_chain(n):
    names = [f"p{i}" for i in range(n)]
    assert parse(" | ".join(names)) == choice(*map(Literal, names))
    options = parse(" | ".join(f"(a ; {p})" for p in names))
    assert isinstance(options, Choice) and len(options.options) == n
    assert len(decompose(options)) == n and nesting(options) == 1


def test_choice_of_long_sequences():
    """A.6's long-horizon family with a horizon of 300: three 300-step terms."""
    props = [f"p{i:03}" for i in range(300)]
    task = sample_long_horizon(np.random.default_rng(0), props, 300)
    assert parse(str(task)) == task and depth(task) == 300
    term = decompose(task)[0]
    current = task
    for literal in term[:20]:
        current = progress(current, {literal.name})
    assert depth(current) == 280 and seq(*term[20:]) in current.options
    assert satisfies(task, [{lit.name} for lit in term])
    assert unsafe_symbols(task, props[:5]) == set()


def test_progression_along_a_long_chain():
    names = [f"p{i}" for i in range(300)]
    formula = parse(" ; ".join(names))
    current = formula
    for k, name in enumerate(names):
        assert current != TRUE and depth(current) == 300 - k
        current = progress(current, {name})
    assert current == TRUE
    trace = [{name} for name in names]
    assert satisfies(formula, trace) and not satisfies(formula, trace[:-1])
    assert decompose(formula) == [[Literal(n) for n in names]]
    assert implies(formula, parse(" ; ".join(names[1:])))
    assert simplify(formula) == formula and size(formula) == 601
    assert to_ltlf(formula, names).count("X(") == 299


@pytest.mark.parametrize("other", ["a & b", " & ".join(["a"] * 300)])
def test_conjunction_is_not_part_of_the_language(other):
    with pytest.raises(FormulaError, match="unexpected character '&'") as caught:
        parse(other)
    assert caught.value.position == 2


def test_until_does_not_chain_however_long():
    with pytest.raises(FormulaError, match="cannot be chained") as caught:
        parse(" U ".join(["a"] * 300))
    assert caught.value.position == 6


def test_nesting_up_to_the_limit_parses():
    formula = parse(nested_text(MAX_NESTING))
    assert nesting(formula) == MAX_NESTING
    assert formula == nested_formula(MAX_NESTING)


@pytest.mark.parametrize("levels", [MAX_NESTING + 1, 300])
def test_too_deep_text_names_the_limit(levels):
    text = nested_text(levels)
    with pytest.raises(FormulaError) as caught:
        parse(text)
    error = caught.value
    assert f"MAX_NESTING = {MAX_NESTING}" in str(error) and "nested too deeply" in str(error)
    assert error.text == text and f"position {error.position}" in str(error)
    # reported where the first sequence over the limit starts
    assert error.position == (levels - MAX_NESTING - 1) * len("a ; (b | ")
    assert text[error.position :].startswith("a ; ")


def test_too_deep_formula_built_in_code():
    inner = nested_formula(MAX_NESTING)
    with pytest.raises(FormulaError, match=f"MAX_NESTING = {MAX_NESTING}") as caught:
        seq(A, choice(B, inner))
    assert caught.value.position is None and caught.value.text is None
    with pytest.raises(FormulaError):
        Sequence((Reach(A), choice(B, inner)))
    with pytest.raises(FormulaError):  # the loop that would build something 300 deep stops
        nested_formula(300)


def _frames() -> int:
    frame, count = sys._getframe(), 0
    while frame is not None:
        frame, count = frame.f_back, count + 1
    return count


def test_every_function_fits_the_recursion_limit_at_the_limit():
    """At MAX_NESTING every function needs far fewer frames than Python's default 1000."""
    formula, other = nested_formula(MAX_NESTING), nested_formula(MAX_NESTING - 1)
    props = sorted(propositions(formula))
    clear_caches()
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(_frames() + 500)
    try:
        assert parse(str(formula)) == formula and hash(formula) == hash(nested_formula(MAX_NESTING))
        assert repr(formula) and pickle.loads(pickle.dumps(formula)) == formula
        assert decompose(formula)[0] == [A] * MAX_NESTING + [B]
        assert depth(formula) == 2 and size(formula) > 0
        assert progress(formula, {"a"}) not in (TRUE, FALSE)
        assert unsafe_symbols(formula, props) == set()
        assert satisfies(formula, [{"a"}, {"b"}] * 3)
        assert to_ltlf(formula, props) and simplify(formula) == formula
        assert implies(other, formula)  # both are equivalent to a ; b
    finally:
        sys.setrecursionlimit(old)
    assert nesting(pickle.loads(pickle.dumps(formula))) == MAX_NESTING


@settings(max_examples=200, deadline=None)
@given(formulas, step_sets)
def test_progression_never_nests_deeper(formula, step):
    # so a task that was accepted can always be progressed
    assert nesting(progress(formula, step)) <= nesting(formula)


def test_task_command_reports_a_too_deep_formula():
    from fdo.cli.task_cmd import task

    app = typer.Typer()
    app.command()(task)
    result = CliRunner().invoke(app, [nested_text(300)])
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: formula nested too deeply")
    assert f"MAX_NESTING = {MAX_NESTING}" in result.output
    assert "Traceback" not in result.output and isinstance(result.exception, SystemExit)
    chain = CliRunner().invoke(app, [" ; ".join(["a", "b"] * 150)])
    assert chain.exit_code == 0, chain.output
    assert "depth    300" in chain.output
