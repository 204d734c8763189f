"""LTL automata against flloat's LTLf semantics and against TTL, reach-avoid sequences, the
co-safe refusal and the task sets."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest
from flloat.parser.ltlf import LTLfParser
from hypothesis import given, settings
from hypothesis import strategies as st

from fdo.logic import (
    DEEPLTL_LETTER,
    TRUE,
    AutomatonTask,
    FormulaError,
    advance,
    decompose,
    depth,
    family_sampler,
    is_open,
    parse_task,
    progress,
    satisfies,
    to_automaton,
    to_ltlf,
    unsafe_symbols,
)
from fdo.logic.ltl.automaton import MAX_STATES
from fdo.logic.ltl.syntax import LTL, ap, parse_ltl

from .strategies import ALPHABET, formulas, traces

_flloat = LTLfParser()


def L(op, *args):
    return LTL(op, tuple(args))


# Syntactically co-safe LTL over a, b, c: negation on atoms, X F U & |.
_atoms = st.one_of(
    st.sampled_from(ALPHABET).map(ap), st.sampled_from(ALPHABET).map(lambda n: L("!", ap(n)))
)
cosafe = st.recursive(
    _atoms,
    lambda kids: st.one_of(
        st.tuples(st.sampled_from(["X", "F"]), kids).map(lambda t: L(t[0], t[1])),
        st.tuples(st.sampled_from(["&", "|", "U"]), kids, kids).map(lambda t: L(t[0], t[1], t[2])),
    ),
    max_leaves=6,
)
single_events = st.lists(
    st.sampled_from([frozenset()] + [frozenset((p,)) for p in ALPHABET]), min_size=1, max_size=7
)
SETS = [frozenset(c) for k in range(4) for c in combinations(ALPHABET, k)]
any_events = st.lists(st.sampled_from(SETS), min_size=1, max_size=7)


def _flloat_holds(formula: LTL, trace) -> bool:
    interpretation = [{p: p in step for p in ALPHABET} for step in trace]
    return _flloat(str(formula)).truth(interpretation, 0)


def _run(automaton, trace):
    """The states after each step (the start state first)."""
    q, out = automaton.initial, [automaton.initial]
    for step in trace:
        q = automaton.step(q, step)
        out.append(q)
    return out


def _check(formula, trace, single_event):
    try:
        aut = to_automaton(formula, ALPHABET, single_event=single_event, cosafe=False)
    except FormulaError:
        return  # too big: refused, not wrong
    states = _run(aut, trace)
    rng = np.random.default_rng(len(trace))
    pool = [frozenset()] + [frozenset((p,)) for p in ALPHABET] if single_event else SETS
    for k in range(1, len(trace) + 1):
        prefix = trace[:k]
        if _flloat_holds(formula, prefix):  # an LTLf model is a good prefix
            assert any(aut.accepting(q) for q in states[: k + 1]), (str(formula), prefix)
        q = states[k]
        for _ in range(3):
            tail = [pool[int(i)] for i in rng.integers(len(pool), size=12)]
            if aut.accepting(q):  # every continuation satisfies it
                assert _flloat_holds(formula, prefix + tail), (str(formula), prefix, tail)
            if aut.rejecting(q):  # no continuation does
                assert not _flloat_holds(formula, prefix + tail), (str(formula), prefix, tail)


@settings(max_examples=1500, deadline=None)
@given(cosafe, single_events)
def test_single_event_automaton_agrees_with_flloat(formula, trace):
    _check(formula, trace, single_event=True)


@settings(max_examples=700, deadline=None)
@given(cosafe, any_events)
def test_subset_automaton_agrees_with_flloat(formula, trace):
    _check(formula, trace, single_event=False)


@settings(max_examples=500, deadline=None)
@given(formulas, traces(max_size=6, min_size=1))
def test_ttl_through_ltlf_accepts_what_ttl_satisfies(formula, trace):
    """A TTL task written as LTL (its LTLf translation) is done on the same traces."""
    aut = to_automaton(to_ltlf(formula, ALPHABET), ALPHABET, single_event=False, cosafe=False)
    states = _run(aut, trace)
    for k in range(1, len(trace) + 1):
        assert aut.accepting(states[k]) == satisfies(formula, trace[:k]), (str(formula), trace)


def test_acceptance_is_semantic():
    # a good prefix is read before any step: the task holds at once
    assert parse_task("ltl:X (a | !a)") == TRUE
    assert parse_task("ltl:F a | F !a") == TRUE  # the first step has a or not
    aut = to_automaton("F b & (X a | X !a)")  # the X part is decided: only F b is left
    assert aut.n_states == to_automaton("F b").n_states
    assert not aut.accepting(aut.initial)


@pytest.mark.parametrize("text", ["G a", "G F a", "F G a", "F a & G !b", "a W b & G !c"])
def test_formulas_without_a_good_prefix_are_infinite_horizon_tasks(text):
    with pytest.raises(FormulaError, match="no good prefix"):
        to_automaton(text)
    pytest.importorskip("spot")
    task = parse_task("ltl:" + text)
    assert task.infinite and str(task) == "ltl:" + str(parse_ltl(text))


def test_unsatisfiable_is_refused_as_such():
    with pytest.raises(FormulaError, match="can never be satisfied"):
        parse_task("ltl:a & !a")


def test_weak_operators_are_tasks_that_may_never_end():
    pytest.importorskip("spot")
    t = parse_task("ltl:a W b")  # G a satisfies it: no good prefix needed, an infinite task
    assert t.infinite
    assert not is_open(advance(t, set())[0])  # neither a nor b: a W b is broken
    assert advance(t, {"a"})[1]  # every step of a or after b is an accepting visit
    assert isinstance(parse_task("ltl:(a W b) & F b"), AutomatonTask)  # a guarantee: finite


def test_size_limit_is_named(monkeypatch):
    import fdo.logic.ltl.automaton as automaton

    monkeypatch.setattr(automaton, "MAX_STATES", 5)
    automaton._build.cache_clear()
    try:
        with pytest.raises(FormulaError, match="MAX_STATES = 5"):
            to_automaton("F (a & F (b & F c)) & F (d & F e)")
    finally:
        automaton._build.cache_clear()
    assert MAX_STATES >= 1000


def test_a_step_holding_two_propositions_needs_a_subset_automaton():
    with pytest.raises(FormulaError, match="several propositions to hold at one step"):
        to_automaton("F (a & b)")
    aut = to_automaton("F (a & b) | F c")
    with pytest.raises(ValueError, match="single_event"):
        aut.step(aut.initial, {"a", "b"})
    aut = to_automaton("F (a & b)", single_event=False)
    assert aut.accepting(aut.step(aut.initial, {"a", "b"}))


def test_unknown_proposition_is_named():
    with pytest.raises(ValueError, match="'zz'"):
        to_automaton("F zz", ("a", "b"))


def test_minimal_state_counts():
    # F a: waiting, done. a U b: waiting, done, dead. F (a & F b): three plus nothing.
    assert to_automaton("F a").n_states == 2
    assert to_automaton("a U b").n_states == 3
    assert to_automaton("F (a & F b)").n_states == 3
    # the same language written two ways gives the same automaton size
    assert to_automaton("F a & F b").n_states == to_automaton("F (a & F b) | F (b & F a)").n_states


def test_reach_avoid_of_the_deepltl_tasks():
    V = tuple("abcdefghijkl")
    aut = to_automaton(DEEPLTL_LETTER[1], V)  # (F d) & (!f U (d & F b))
    (path,) = aut.reach_avoid(aut.initial)
    assert [sorted(ra.reach) for ra in path] == [["d"], ["b"]]
    assert path[0].avoid == {"f"} and path[1].avoid == frozenset()
    aut = to_automaton(DEEPLTL_LETTER[3], V)  # !a U (b & (!c U (d & (!e U f))))
    first = aut.reach_avoid(aut.initial)[0]
    assert [sorted(ra.reach) for ra in first] == [["b"], ["d"], ["f"]]
    assert [sorted(ra.avoid) for ra in first] == [["a"], ["a", "c"], ["a", "c", "e"]]
    assert all(ra.empty == "stay" for ra in first)
    aut = to_automaton("a U b", V)
    (path,) = aut.reach_avoid(aut.initial)
    assert path[0].empty == "avoid" and path[0].reach == {"b"}


def test_ltl_task_faces_of_the_planner():
    V = tuple("abcdefghijkl")
    t = parse_task("ltl:" + DEEPLTL_LETTER[0], V)  # F (a & (!b U c)) & F d
    seqs = {"".join(lit.name for lit in s) for s in decompose(t)}
    assert seqs == {"acd", "adc", "dac"}
    assert depth(t) == 3 and unsafe_symbols(t, V) == set()
    after_a = progress(t, {"a"})
    assert depth(after_a) == 2
    assert depth(progress(after_a, {"b"})) == 3  # b is a setback: !b U c broke, a again
    t = parse_task("ltl:" + DEEPLTL_LETTER[1], V)
    assert unsafe_symbols(t, V) == {"f"}
    assert progress(progress(t, {"d"}), {"b"}) == TRUE
    assert str(t) == "ltl:" + "F d & (!f U (d & F b))"
    assert parse_task(str(t), V) == t  # the text of a task reads back to it


def test_an_empty_step_that_advances_is_no_subgoal():
    t = parse_task("ltl:X (F b)", ("a", "b"))
    assert [[lit.name for lit in s] for s in decompose(t)] == [["b"]]


def test_families_draw_valid_tasks():
    V = tuple("abcdefghijkl")
    rng = np.random.default_rng(3)
    for name in ("ltl2action-eventually", "ltl2action-until", "deepltl-letter"):
        draw = family_sampler(name)
        for _ in range(30):
            t = draw(rng, V)
            assert isinstance(t, AutomatonTask) and decompose(t)
    until = [str(family_sampler("ltl2action-until")(rng, V)) for _ in range(50)]
    for text in until:
        letters = [c for c in text.removeprefix("ltl:") if c.isalpha() and c != "U"]
        assert len(letters) == len(set(letters))  # distinct propositions
    assert {text.count("U") for text in until} >= {1, 2, 3}


def test_detours_are_no_plans():
    """After b in !a U (b & (!c U d)), an a only drops the chance of a second b: the state it
    leads to accepts less than the one it leaves, so no ranked sequence reaches a there; the
    reach-avoid sequences (every simple path) still list it."""
    V = tuple("abcd")
    t = parse_task("ltl:!a U (b & (!c U d))", V)
    assert [[lit.name for lit in s] for s in decompose(t)] == [["b", "d"]]
    aut = t.automaton
    after_b = aut.step(aut.initial, {"b"})
    after_ba = aut.step(after_b, {"a"})
    assert aut.included(after_ba, after_b) and not aut.included(after_b, after_ba)
    assert any(len(p) == 3 for p in aut.reach_avoid(aut.initial))  # b, a, d is a simple path
    # a step into a bigger language is kept: (a ; b ; c) | (d ; e) may start with a
    t = parse_task("ltl:F (a & F (b & F c)) | F (d & F e)", V + ("e",))
    assert {"de", "abc"} <= {"".join(lit.name for lit in s) for s in decompose(t)}
