"""Sizes have upper bounds (a replay, a rollout or a net past them would exhaust memory before
the first step), and a refused setting says what it must be."""

import re

import pytest

from fdo.agents import TrainConfig

NAV = dict(env="nav1-point")


@pytest.mark.parametrize(
    "values, message",
    [
        (dict(buffer_size=10**12), "buffer_size=1000000000000 must be in 1..100,000,000"),
        ({**NAV, "ppo_steps": 2**30}, "ppo_steps=1073741824 must be in 1..1,048,576"),
        (dict(hidden=(100_000, 100_000)), "hidden=(100000, 100000) must be 1 to 16 widths"),
        (dict(hidden=(64,) * 17), "1 to 16 widths, each in 1..8192"),
        ({**NAV, "perception_hidden": (9000,)}, "perception_hidden=(9000,) must be"),
        (dict(max_level=100_000), "max_level=100000 must be >= 1 and <= 75, the episode limit"),
        (dict(env="room", max_level=101), "<= 100, the episode limit of room"),
        (dict(eval_episodes=10**9), "eval_episodes=1000000000 must be in 1..100,000"),
        (dict(num_envs=10**6), "num_envs=1000000 must be in 1..65,536"),
        (dict(n_candidates=10**9), "n_candidates=1000000000 must be in 1..1024"),
    ],
)
def test_sizes_past_their_bound_are_refused_naming_field_value_and_bound(values, message):
    with pytest.raises(ValueError, match=f"invalid training config: .*{re.escape(message)}"):
        TrainConfig(**values)


@pytest.mark.parametrize(
    "values, message",
    [
        (dict(batch_size=10**9), "batch_size=1000000000 must be >= 1 and must not exceed "
         "buffer_size=1000000"),
        (dict(v_batch_size=1000), "v_batch_size=1000 must be >= 1 and must not exceed "
         "batch_size=256"),
        ({**NAV, "ppo_minibatch": 4096}, "ppo_minibatch=4096 must be >= 1 and must not exceed "
         "ppo_steps=2048"),
        ({**NAV, "v_target": "bogus"}, "v_target='bogus' must be one of 'eq2', 'lambda'"),
        ({**NAV, "action_squash": "x"}, "action_squash='x' must be one of 'clip', 'tanh'"),
        ({**NAV, "actor_mean": "relu"}, "actor_mean='relu' must be one of 'linear', 'tanh'"),
        (dict(gamma=1.0), "gamma=1.0 must be in (0, 1)"),
    ],
)  # fmt: skip
def test_a_refusal_names_the_field_and_what_it_must_be(values, message):
    with pytest.raises(ValueError) as err:
        TrainConfig(**values)
    assert message in str(err.value)
    if "batch_size=1000000000" in message:
        assert "buffer_size=1000000 must" not in str(err.value)  # the batch is what is wrong


def test_the_bounds_admit_every_preset_and_sizes_up_to_them():
    from fdo.agents import TRAIN_PRESETS, preset

    for name in TRAIN_PRESETS:
        preset(name)
    TrainConfig(buffer_size=100_000_000, hidden=(8192,) * 2, max_level=75, eval_episodes=100_000)
    TrainConfig(**NAV, ppo_steps=1_048_576)
