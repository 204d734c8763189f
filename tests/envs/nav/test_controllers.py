"""The scripted go-to-zone controller reaches its zones within the horizon, never faster than
the yardstick allows; the random controller stays in the action space."""

import numpy as np
import pytest

from fdo.envs import make_batch
from fdo.envs.nav.controllers import GoToZone, random_actions
from fdo.envs.nav.yardstick import step_lower_bound


@pytest.mark.parametrize(
    "env_id, colours, B",
    [("nav1-point", ["green", "yellow", "blue"], 8), ("nav1-car", ["green", "blue"], 4)],
)
def test_scripted_controller_visits_its_colours_no_faster_than_the_bound(env_id, colours, B):
    world = make_batch(env_id, B)
    world.reset(seed=0)
    control = GoToZone(world, colours)
    finished = np.full(B, -1)
    for t in range(world.max_episode_steps + 1):
        actions = control()  # first moves each env's stage on if it stands in its target
        finished[(finished < 0) & control.done] = t  # t steps taken so far
        if control.done.all():
            break
        world.step(actions)
    assert (finished > 0).all(), f"not all envs finished: stages {control.stage}"
    for b in range(B):
        bound = step_lower_bound(world.get_layout(b), [colours], world.propositions, env_id[5:])
        assert bound <= finished[b], (b, bound, finished[b])


def test_random_actions_fit_the_action_space():
    world = make_batch("zones", 3)
    world.reset(seed=1)
    a = random_actions(np.random.default_rng(0), 3)
    assert a.shape == (3, 2) and all(world.action_space.contains(x.astype(np.float32)) for x in a)
    with pytest.raises(ValueError, match="colours"):
        GoToZone(world, ["green"])
