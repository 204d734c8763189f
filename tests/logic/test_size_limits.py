"""Big tasks end in an answer or a clear refusal within seconds, never a RecursionError or a
wait of minutes."""

import time

import pytest

from fdo.logic import DEEPLTL_LETTER, DEEPLTL_ZONES, FormulaError, parse_task
from fdo.logic.ltl import automaton as A
from fdo.logic.ltl import progress as P
from fdo.logic.ltl.syntax import parse_ltl


@pytest.mark.parametrize("op", ["&", "|"])
def test_a_long_flat_chain_is_one_node_not_a_deep_tree(op):
    text = f" {op} ".join(["F a"] * 1000)
    f = parse_ltl(text)
    assert f.op == op and len(f.args) == 1000
    assert parse_ltl(str(f)) == f
    nested = parse_ltl(f"(a {op} b) {op} c")
    assert parse_ltl(str(nested)) == nested  # an explicit bracket survives printing
    parse_task("ltl:" + text)  # no RecursionError anywhere on the way to the automaton


@pytest.mark.parametrize(
    "text, message",
    [
        (" & ".join(f"F p{i}" for i in range(30)), "too large to build"),
        (" & ".join(f"F p{i}" for i in range(64)), "too large to build"),
    ],
)
def test_big_automata_are_refused_within_seconds(text, message):
    t = time.perf_counter()
    with pytest.raises(FormulaError, match=message):
        parse_task("ltl:" + text)
    assert time.perf_counter() - t < 5.0


def test_ten_g_f_conjuncts_translate_within_seconds():
    pytest.importorskip("spot")
    t = time.perf_counter()
    task = parse_task("ltl:" + " & ".join(f"G F p{i}" for i in range(10)))
    assert time.perf_counter() - t < 5.0
    assert task.infinite and task.automaton.marks == 10


def test_an_infinite_task_whose_automaton_explodes_is_refused_within_seconds():
    pytest.importorskip("spot")
    text = " & ".join(f"F p{i}" for i in range(30)) + " & G F q"  # 2^30 states
    t = time.perf_counter()
    with pytest.raises(FormulaError, match="did not translate|too large|exceeds"):
        parse_task("ltl:" + text)
    assert time.perf_counter() - t < 10.0


def test_the_peers_task_sets_are_far_inside_the_budget():
    for text in (*DEEPLTL_ZONES, *DEEPLTL_LETTER):
        A.to_automaton(text)
        assert P.MAX_WORK - P._Budget.left < P.MAX_WORK // 100
