"""The planner in a world whose steps hold several propositions (FlatWorld): it ranks plans of
assignments, keeps off subgoals the agent lacks, and shields the bad labels."""

import numpy as np

from fdo.agents.options.dqn.agent import DQNAgent
from fdo.agents.options.subgoals import world_assignments
from fdo.agents.presets import preset
from fdo.envs import make_batch
from fdo.envs.flat import ASSIGNMENTS, PROPOSITIONS, FlatLayout
from fdo.logic import Conjunction, Literal, parse_task
from fdo.planner import OptionPlanner


def test_the_planner_runs_plans_of_assignments_and_shields_them():
    config = preset("flatworld", hidden=(16, 16), gcn_steps=1)
    agent = DQNAgent(config, (2,), 9, PROPOSITIONS, assignments=world_assignments(ASSIGNMENTS))
    world = make_batch("flatworld", 2)
    world.reset(layouts=[FlatLayout(-1.66, -1.05), FlatLayout(1.5, 1.5)])
    tasks = [
        parse_task(
            "ltl:(!red U (green & blue & aqua)) & F (orange & F (red & magenta))",
            PROPOSITIONS,
            single_event=False,
        ),
        parse_task("ltl:F (red & yellow) | F (blue & green)", PROPOSITIONS, single_event=False),
    ]
    planner = OptionPlanner(agent)
    planner.reset(tasks)
    for _ in range(5):
        actions = planner.act(world.observe())
        assert actions.shape == (2,) and ((0 <= actions) & (actions < 9)).all()
        world.step(actions)
        planner.observe(world.labels())
    first = planner.history[0][0].sequence
    assert any(isinstance(g, Conjunction) for g in first)
    # red & yellow never holds in FlatWorld: no plan names it
    assert all(str(g) != "red & yellow" for p in planner.history[1] for g in p.sequence)
    assert planner.history[1][0].sequence == (Conjunction(("blue", "green")),)
    # red falsifies the first task before green & blue & aqua: its option is shielded
    assert agent.space.index(Literal("red")) in planner.unsafe[0]


def test_kappa_is_fitted_on_flatworlds_sampled_one_step_labels():
    from fdo.envs.flat import BatchedFlatWorld, label_masks
    from fdo.envs.flat.world import DIRECTIONS, STEP
    from fdo.planner.safety import calibrate_kappa

    obs, after = BatchedFlatWorld(1).one_step(400, np.random.default_rng(0))
    assert obs.shape == (400, 2) and after.shape == (400, 9)
    assert (label_masks(obs.astype(np.float64)) == 0).all()  # starts where nothing holds
    expect = label_masks((obs[:, None].astype(np.float64) + DIRECTIONS * STEP).reshape(-1, 2))
    assert np.array_equal(after.ravel(), expect)
    assert (after != 0).any(1).mean() > 0.3  # half are drawn next to a circle
    config = preset("flatworld", hidden=(16, 16), gcn_steps=1)
    agent = DQNAgent(config, (2,), 9, PROPOSITIONS, assignments=world_assignments(ASSIGNMENTS))
    kappa, precision, recall = calibrate_kappa(agent, "flatworld", layouts=2)
    assert np.isfinite(kappa) and 0 <= precision <= 1 and 0 <= recall <= 1
