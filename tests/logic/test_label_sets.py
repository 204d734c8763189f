"""Tasks where a step may hold several propositions: the subgoals of several propositions that
their plans name (finite automata and Büchi automata), and what the shield avoids."""

import pytest

from fdo.agents.options.subgoals import SubgoalSpace, world_assignments
from fdo.envs.flat import ASSIGNMENTS, PROPOSITIONS
from fdo.logic import Conjunction, Literal, candidates, parse_task, subgoal_of
from fdo.planner.safety import avoided_subgoals, exempt, label_sets

SPACE = SubgoalSpace(PROPOSITIONS, world_assignments(ASSIGNMENTS))


def plans(text, width=6):
    task = parse_task(text, PROPOSITIONS, single_event=False)
    return [tuple(str(g) for g in c.sequence) for c in candidates(task, width)]


def test_a_conjunction_is_a_subgoal_of_its_own():
    c = subgoal_of(["red", "magenta"])
    assert c == Conjunction(("magenta", "red")) and str(c) == "magenta & red"
    assert c.reached({"red", "magenta", "blue"}) and not c.reached({"red"})
    assert subgoal_of(["red"]) == Literal("red")
    with pytest.raises(ValueError):
        Conjunction(("red",))


def test_a_finite_task_plans_through_assignments():
    got = plans("ltl:F ((red & magenta) & F ((blue & green) & F yellow))")
    assert ("magenta & red", "blue & green", "yellow") in got
    assert all(len(p) <= 3 for p in got)
    got = plans("ltl:((!yellow & !orange) U (green & blue)) & (!green U magenta)")
    assert ("magenta", "blue & green") in got
    # a one-proposition world's automaton keeps its literal plans
    single = parse_task("ltl:F (a & F b)", ["a", "b"])
    assert [tuple(map(str, c.sequence)) for c in candidates(single)] == [("a", "b")]


def test_an_infinite_task_unrolls_its_cycle_of_assignments():
    pytest.importorskip("spot")
    got = plans("ltl:GF (blue & green) & GF (red & magenta)")
    assert ("magenta & red", "blue & green") * 3 in got or (
        "blue & green",
        "magenta & red",
    ) * 3 in got
    for p in plans("ltl:GF (aqua & blue) & GF red & GF yellow & G !green"):
        assert not any("green" in g.split(" & ") for g in p)


def test_the_shield_avoids_the_smallest_part_that_is_bad_everywhere():
    assert label_sets(SubgoalSpace(["a", "b"])) is None
    # green before magenta falsifies: every label with green is bad, so `green` is avoided
    task = parse_task(
        "ltl:((!yellow & !orange) U (green & blue)) & (!green U magenta)",
        PROPOSITIONS,
        single_event=False,
    )
    assert {str(g) for g in avoided_subgoals(task, SPACE)} == {"green", "orange", "yellow"}
    # blue alone falsifies, blue with green accepts: `blue` is avoided, and exempt while the
    # plan goes for `blue & green`
    task = parse_task("ltl:!blue U (blue & green)", PROPOSITIONS, single_event=False)
    avoid = avoided_subgoals(task, SPACE)
    assert [str(g) for g in avoid] == ["blue"]
    assert exempt(avoid, subgoal_of(["blue", "green"])) == []
    assert exempt(avoid, Literal("green")) == avoid
    # a world of one proposition per step avoids what it always did
    plain = SubgoalSpace(list("abc"))
    task = parse_task("ltl:!a U b", ["a", "b", "c"])
    assert avoided_subgoals(task, plain) == [Literal("a")]


def test_a_setback_is_judged_by_the_labels_the_world_shows():
    from fdo.logic import advance
    from fdo.planner.safety import label_distance

    task = parse_task("ltl:F (orange & (!red U magenta))", PROPOSITIONS, single_event=False)
    after, _ = advance(task, {"orange"})
    # the automaton alone counts {orange, magenta} as one step; FlatWorld never shows it
    assert task.distance() == 1 and label_distance(task, label_sets(SPACE)) == 2
    assert label_distance(after, label_sets(SPACE)) == 1
    # so red, which sends the task back to needing orange again, is avoided after orange
    assert [str(g) for g in avoided_subgoals(after, SPACE)] == ["red"]
    assert avoided_subgoals(task, SPACE) == []
