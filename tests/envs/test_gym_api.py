"""Every registered id: Gymnasium's checker, seeding, pickling, batched equals single."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fdo.envs import ENV_ALIASES, ENV_SPECS, make_batch, resolve_env_id
from fdo.envs.labels import symbols_of

IDS = list(ENV_SPECS)


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_without_warnings(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for mode in ("rgb_array", "ansi"):
            env = gym.make(env_id, render_mode=mode)
            check_env(env.unwrapped)
            env.reset(seed=0)
            frame = env.render()
            if mode == "rgb_array":
                w = env.unwrapped.world
                assert frame.shape == (w.height * 24, w.width * 24, 3) and frame.dtype == np.uint8
            else:
                assert isinstance(frame, str) and "@" in frame
            env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_batched_equals_single(env_id):
    seed, steps = 11, 40
    actions = np.random.default_rng(seed).integers(0, 4, size=steps)
    env = gym.make(env_id)
    obs, info = env.reset(seed=seed)
    world = make_batch(env_id, 3)
    bobs = world.reset(seed=seed)
    assert env.observation_space.contains(obs)
    assert (bobs[0] == obs).all()
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(int(a))
        bobs, labels = world.step(np.array([a, 0, 1]))
        assert (bobs[0] == obs).all()
        expected = symbols_of(labels[0], world.propositions)
        assert info["propositions"] == expected
        assert reward == 0.0 and not terminated
    assert env.spec.max_episode_steps == world.max_episode_steps


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_determinism_and_pickling(env_id):
    env = gym.make(env_id).unwrapped
    o1, _ = env.reset(seed=3)
    o2, _ = env.reset(seed=3)
    assert (o1 == o2).all()
    clone = pickle.loads(pickle.dumps(env))
    for a in [0, 1, 2, 3, 3, 2]:
        assert (env.step(a)[0] == clone.step(a)[0]).all()
    o3, _ = env.reset(seed=4)
    assert env.world.get_layout(0) != clone.world.get_layout(0) or not (o3 == o1).all()


def test_time_limit_truncates():
    env = gym.make("fdo/Letter-v0")
    env.reset(seed=0)
    for t in range(75):
        *_, truncated, _ = env.step(0)
        assert truncated == (t == 74)


def test_ids_and_presets():
    for name, env_id in ENV_ALIASES.items():
        assert resolve_env_id(name) == env_id == resolve_env_id(env_id)
    with pytest.raises(ValueError, match="known: fdo/Letter-v0"):
        resolve_env_id("fdo/Nope-v0")
    world = make_batch("letter", 4, n=9, max_episode_steps=10)
    assert world.observation_shape == (5, 9, 9) and world.max_episode_steps == 10
    assert world.reset(seed=0).shape == (4, 5, 9, 9)
