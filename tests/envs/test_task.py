"""TaskEnv: progression, rewards, termination, truncation, sampled tasks."""

import gymnasium as gym
import numpy as np
import pytest

from fdo.envs import TaskEnv, make_task_env
from fdo.envs.grid.scenarios import SCENARIOS
from fdo.logic import FALSE, TRUE, parse, sample_dnf


def _fig2_env(task, **kw):
    sc = SCENARIOS["figure2"]
    env = TaskEnv(gym.make(sc.env_id, **sc.world_kwargs), task=task, **kw)
    env.reset(seed=0, options={"layout": sc.layout})
    return env, sc


def test_rewards_and_termination_on_success():
    env, sc = _fig2_env("wood ; diamond ; ax")
    total = 0.0
    for t, a in enumerate(sc.optimal_actions):
        _, r, terminated, truncated, info = env.step(a)
        total += r
        assert terminated == (t == len(sc.optimal_actions) - 1) and not truncated
    assert info["formula"] == TRUE and info["propositions"] == frozenset({"ax"})
    assert total == pytest.approx(1.0 - 0.01 * sc.optimal_steps)


def test_progression_after_first_subgoal():
    env, _ = _fig2_env("wood ; diamond ; ax")
    for a in [0, 0]:
        _, r, *_ = env.step(a)
        assert r == pytest.approx(-0.01)
    _, _, terminated, _, info = env.step(0)  # the wood above
    assert not terminated and info["formula"] == parse("diamond ; ax")


def test_failure_terminates_without_bonus():
    env, _ = _fig2_env("!wood U ax", step_cost=0.5)
    env.step(3)
    _, r, terminated, _, info = env.step(3)  # steps on the wood on the left
    assert terminated and info["formula"] == FALSE and r == pytest.approx(-0.5)


def test_truncation_at_the_limit():
    env, _ = _fig2_env("diamond", max_episode_steps=3)
    flags = [env.step(2)[3] for _ in range(3)]  # down, away from everything
    assert flags == [False, False, True]
    env = make_task_env("letter", task="a")
    assert env.max_episode_steps == 75


def test_sampled_tasks_are_seeded():
    def sampler(rng):
        return sample_dnf(rng, "abcde", n_terms=2, term_length=2)

    env = make_task_env("letter", task_sampler=sampler)
    _, i1 = env.reset(seed=7)
    obs1 = env.unwrapped.world.get_layout(0)
    _, i2 = env.reset(seed=7)
    assert i1["formula"] == i2["formula"] and obs1 == env.unwrapped.world.get_layout(0)
    _, i4 = env.reset(options={"task": "a ; b"})
    assert i4["formula"] == parse("a ; b")
    with pytest.raises(ValueError):
        TaskEnv(gym.make("fdo/Letter-v0"))


def test_random_rollout_matches_progression():
    from fdo.logic import progress

    env = make_task_env("room", task="a ; b", max_episode_steps=5000)
    _, info = env.reset(seed=1)
    f = info["formula"]
    rng = np.random.default_rng(0)
    for _ in range(5000):
        obs, r, terminated, truncated, info = env.step(int(rng.integers(4)))
        f = progress(f, info["propositions"])
        assert info["formula"] == f and obs.dtype == np.uint8
        assert r == pytest.approx(-0.01 + (1.0 if f == TRUE else 0.0))
        assert terminated == (f in (TRUE, FALSE)) and not truncated
        if terminated:
            break
    assert terminated
