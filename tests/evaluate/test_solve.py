"""The Python recipe: ``fdo.solve(agent, task)``, the same for grid and Navigation agents."""

import pytest

import fdo
from fdo.envs import ContinuousWorld, ExactWorld, ReplayableWorld, make_batch
from fdo.envs.grid.oracle import optimal_steps
from fdo.logic import parse_task

LETTERWORLD = "checkpoints/letterworld.pt"


def test_a_grid_agent_solves_one_task_in_a_few_lines():
    agent = fdo.load(LETTERWORLD)
    ep = fdo.solve(agent, "ltl:F (a & F b)", seed=3)
    assert ep.success and ep.outcome == "success" and not ep.infinite
    assert ep.steps >= ep.optimum > 0 and ep.visits == 1
    assert len(ep.positions) == ep.steps + 1 and len(ep.labels) == ep.steps
    assert "b" in ep.labels[-1]  # the step that finished it holds b
    assert ep.plans and ep.plans[0].step == 0 and ep.plans[0].sequence
    world = make_batch(ep.env, 1)  # the optimum is the oracle's on the episode's layout
    world.reset(seed=3)
    task = parse_task("ltl:F (a & F b)", world.propositions)
    assert optimal_steps(world.tabular(0), task, 75).steps == ep.optimum


def test_an_infinite_task_and_a_family_from_a_path():
    pytest.importorskip("spot")
    ep = fdo.solve(LETTERWORLD, "ltl:GF a & GF b", seed=3)
    assert ep.infinite and ep.outcome == "horizon" and ep.steps == 75
    assert 0 < ep.visits <= ep.optimum
    ep = fdo.solve("checkpoints/letter.pt", "dnf", seed=5)  # a sampled task
    assert ep.task and ep.steps == len(ep.labels)


def test_a_navigation_agent_solves_with_the_same_call():
    pytest.importorskip("mujoco")
    ep = fdo.solve(fdo.load("checkpoints/pointltl2.pt"), "ltl:F blue", seed=3)
    assert ep.success and "blue" in ep.labels[-1]
    assert all(len(p) == 2 and isinstance(p[0], float) for p in ep.positions)
    assert ep.optimum is not None and ep.optimum <= ep.steps


def test_the_grid_planner_refuses_a_navigation_agent_by_name():
    pytest.importorskip("mujoco")
    from fdo.planner import OptionPlanner

    with pytest.raises(TypeError, match="ContinuousOptionPlanner"):
        OptionPlanner(fdo.load("checkpoints/pointltl2.pt"))


def test_the_worlds_carry_the_members_the_evaluation_needs():
    grid = make_batch("letterworld", 1)
    assert isinstance(grid, ExactWorld) and isinstance(grid, ReplayableWorld)
    pytest.importorskip("mujoco")
    nav = make_batch("pointltl2", 1)
    assert isinstance(nav, ContinuousWorld) and not isinstance(nav, ExactWorld)
    nav.close()
