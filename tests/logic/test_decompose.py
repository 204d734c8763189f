"""Algorithm 3: the paper's examples, soundness, completeness, depth."""

from __future__ import annotations

from hypothesis import given, settings

from fdo.logic import FALSE, TRUE, Literal, decompose, depth, parse, progress, satisfies

from .strategies import all_traces, formulas, traces, witness


def names(sequences: list[list[Literal]]) -> list[list[str]]:
    return [[str(lit) for lit in s] for s in sequences]


def test_section_3_2_example_in_order():
    assert names(decompose(parse("a ; (b | c) ; (d | e)"))) == [
        ["a", "b", "d"],
        ["a", "b", "e"],
        ["a", "c", "d"],
        ["a", "c", "e"],
    ]


def test_recursive_example_has_depth_3():
    task = parse("(!a U (b | c)) ; e ; (!f U g)")
    assert names(decompose(task)) == [["b", "e", "g"], ["c", "e", "g"]]
    assert depth(task) == 3


def test_negated_literals_stay_subgoals_and_holds_do_not():
    assert names(decompose(parse("(a ; b ; !e) | (c ; d)"))) == [["a", "b", "!e"], ["c", "d"]]
    assert names(decompose(parse("(a | !b) U c"))) == [["c"]]


def test_duplicates_are_removed():
    assert names(decompose(parse("(!a U b) | b"))) == [["b"]]
    assert names(decompose(parse("(a ; (b | c)) | (a ; c)"))) == [["a", "b"], ["a", "c"]]


def test_constants_and_progressed_formulas():
    assert decompose(TRUE) == [[]]
    assert decompose(FALSE) == []
    assert depth(TRUE) == 0
    assert names(decompose(progress(parse("a ; b ; c"), {"a"}))) == [["b", "c"]]


def test_result_lists_are_fresh():
    task = parse("a ; b")
    decompose(task)[0].pop()
    assert names(decompose(task)) == [["a", "b"]]


@settings(max_examples=200, deadline=None)
@given(formulas)
def test_sound(formula):
    sequences = decompose(formula)
    assert sequences
    for sequence in sequences:
        assert satisfies(formula, witness(sequence))


def reaches_in_order(trace, sequence) -> bool:
    k = 0
    for step in trace:
        if k < len(sequence) and sequence[k].reached(step):
            k += 1
    return k == len(sequence)


def is_covered(formula, trace) -> bool:
    return any(reaches_in_order(trace, s) for s in decompose(formula))


SHORT_TRACES = list(all_traces(3))


@settings(max_examples=30, deadline=None)
@given(formulas)
def test_complete_on_all_short_traces(formula):
    for trace in SHORT_TRACES:
        assert not satisfies(formula, trace) or is_covered(formula, trace)


@settings(max_examples=200, deadline=None)
@given(formulas, traces(max_size=8))
def test_complete_on_random_traces(formula, trace):
    assert not satisfies(formula, trace) or is_covered(formula, trace)


@settings(max_examples=200, deadline=None)
@given(formulas)
def test_depth_is_the_shortest_sequence(formula):
    assert depth(formula) == min(len(s) for s in decompose(formula))
