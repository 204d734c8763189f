"""The paper's motivating examples: the oracle's optimum beats the myopic path."""

import numpy as np
import pytest

from fdo.envs.grid.oracle import myopic_steps, optimal_steps
from fdo.envs.grid.scenarios import SCENARIOS
from fdo.logic import TRUE, decompose, parse, progress


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_scenario_numbers_are_the_oracles(name):
    sc = SCENARIOS[name]
    world = sc.make_world(num_envs=2)
    model = world.tabular(0)
    limit = world.max_episode_steps
    result = optimal_steps(model, sc.task, limit)
    assert result.steps == sc.optimal_steps == len(sc.optimal_actions)
    assert tuple(result.actions) == sc.optimal_actions
    (subgoals,) = decompose(parse(sc.task))
    assert myopic_steps(model, list(subgoals), limit) == sc.myopic_steps > sc.optimal_steps
    f = parse(sc.task)
    for a in sc.optimal_actions:
        world.step(np.array([a, a]))
        f = progress(f, world.symbols(0))
    assert f == TRUE
    assert world.get_layout(1) == sc.layout
