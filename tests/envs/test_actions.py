"""What a grid world's ``step`` takes: one integer action in 0..3 per env, checked at once for
the whole batch (NumPy would read -1 as action 3 and raise a bare IndexError for 99 or 1.5)."""

import gymnasium as gym
import numpy as np
import pytest

from fdo.envs import make_batch


@pytest.mark.parametrize("env", ["letter", "room-ego"])
@pytest.mark.parametrize(
    "actions, named",
    [
        ([0, 1, -1], "env 2: -1"),
        ([99, 0, 2], "env 0: 99"),
        ([0, 1.5, 2], "env 1: 1.5"),
        ([np.nan, 0, 2], "env 0: nan"),
        ([0, 1, np.inf], "env 2: inf"),
        ([True, False, True], "env 0: True"),
        (np.array([0, 4, 250], dtype=np.uint8), "env 1: 4, env 2: 250"),
        ([0, 1], "shape (3,), got (2,)"),
        (2, "shape (3,), got ()"),
    ],
)
def test_a_bad_action_is_refused_naming_it_and_the_allowed_range(env, actions, named):
    world = make_batch(env, 3)
    world.reset(seed=0)
    before = world.state_dict()["state"]
    with pytest.raises(ValueError, match="integer action in 0..3") as err:
        world.step(actions)
    assert named in str(err.value)
    assert world.state_dict()["state"] == before  # a refused step moves no agent


def test_valid_actions_of_any_integer_type_step_alike():
    worlds = [make_batch("letter", 3) for _ in range(3)]
    for w in worlds:
        w.reset(seed=1)
    for acts in ([0, 1, 3], [3, 2, 0], [1, 1, 2]):
        outs = [
            w.step(np.array(acts, dtype=t)) for w, t in zip(worlds, (np.int64, np.int32, np.uint8))
        ]
        for obs, labels in outs[1:]:
            assert np.array_equal(obs, outs[0][0]) and np.array_equal(labels, outs[0][1])


@pytest.mark.parametrize("action", [-1, 4, 99, 1.5, float("nan")])
def test_the_gymnasium_face_refuses_a_bad_action(action):
    env = gym.make("fdo/Letter-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="invalid action"):
        env.step(action)
