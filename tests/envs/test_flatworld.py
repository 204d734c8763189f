"""FlatWorld (DeepLTL's third world): its circles, the 13 assignments, resets, moves, the
square's edge, batched equals single, Gymnasium's checker, checkpoints, its task sets."""

import json
import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fdo.envs import ROBOT_SPECS, ExactWorld, ReplayableWorld, make_batch, resolve_env_id
from fdo.envs.flat import (
    ACTION_NAMES,
    ASSIGNMENTS,
    CIRCLES,
    PROPOSITIONS,
    BatchedFlatWorld,
    FlatLayout,
    label_masks,
)
from fdo.envs.labels import check_propositions, symbols_of

ENV_ID = "fdo/FlatWorld-v0"
FREE = FlatLayout(1.5, 1.5)  # no circle within 0.6 of it


def deepltl_rule(seed, actions):
    """FlatWorld as omega.md states it, one env, scalar Python: the start (redrawn from
    ``default_rng(seed)`` until no colour holds), then each step's position, colours and exit."""
    rng = np.random.default_rng(seed)

    def colours(p):
        return frozenset(c for c, x, y, r in CIRCLES if math.hypot(p[0] - x, p[1] - y) < r)

    pos = rng.uniform(-2.0, 2.0, size=(2,))
    while colours(pos):
        pos = rng.uniform(-2.0, 2.0, size=(2,))
    out = [(pos.copy(), frozenset(), False)]
    d = 1 / np.sqrt(2)
    table = [(0, 1), (1, 0), (0, -1), (-1, 0), (d, d), (d, -d), (-d, d), (-d, -d), (0, 0)]
    for a in actions:
        pos = pos + np.array(table[a]) * 0.08
        out.append((pos.copy(), colours(pos), bool((pos < -2).any() or (pos > 2).any())))
    return out


def test_the_world_is_deepltls():
    assert PROPOSITIONS == tuple(sorted(PROPOSITIONS)) == (
        "aqua", "blue", "green", "magenta", "orange", "red", "yellow",
    )  # fmt: skip
    check_propositions(PROPOSITIONS)
    assert CIRCLES == (
        ("red", -1.4, 0.55, 0.4), ("magenta", -1.1, 1.1, 0.5), ("yellow", -1.0, -1.2, 0.3),
        ("orange", -1.53, -0.5, 0.32), ("blue", 0.1, 0.0, 0.8), ("red", 0.5, -1.3, 0.35),
        ("green", 0.7, 0.7, 0.5), ("green", 1.5, -0.75, 0.4), ("aqua", 0.8, 0.2, 0.3),
    )  # fmt: skip
    world = make_batch("flatworld", 2)
    assert resolve_env_id("flatworld") == ENV_ID and ENV_ID in ROBOT_SPECS
    assert isinstance(world, BatchedFlatWorld) and isinstance(world, ReplayableWorld)
    assert not isinstance(world, ExactWorld)
    assert world.action_kind == "discrete" and world.n_actions == 9 == len(ACTION_NAMES)
    assert world.observation_shape == (2,) and not world.binary_observations
    assert world.max_episode_steps == 500 and world.action_space == gym.spaces.Discrete(9)
    assert world.observation_space.dtype == np.float32 and world.observation_space.shape == (2,)
    assert world.reset(seed=0).dtype == np.float32


def test_exactly_the_13_assignments_occur():
    g = np.linspace(-2.0, 2.0, 1001)
    X, Y = np.meshgrid(g, g)
    masks = np.unique(label_masks(np.stack([X.ravel(), Y.ravel()], axis=1)))
    found = {symbols_of(m, PROPOSITIONS) for m in masks}
    assert found == ASSIGNMENTS and len(found) == 13
    # strictly inside: a circle's rim holds nothing, a hair within holds its colour
    world = make_batch("flatworld", 3)
    world.reset(layouts=[FlatLayout(0.1, 0.8), FlatLayout(0.1, 0.8 - 1e-9), FREE])
    assert [world.symbols(b) for b in range(3)] == [frozenset(), {"blue"}, frozenset()]
    centre = FlatLayout(0.62, 0.38)  # in blue, green and aqua at once
    world.reset(layouts=[centre] * 3)
    assert world.symbols(0) == {"blue", "green", "aqua"} and world.labels()[0].bit_count() == 3


def test_a_reset_never_starts_inside_a_circle():
    world = make_batch("flatworld", 4096)
    obs = world.reset(seed=1)
    for _ in range(3):
        assert (world.labels() == 0).all() and (label_masks(obs) == 0).all()
        assert (np.abs(obs) <= 2).all() and not world.failed().any()
        obs = world.reset_where(np.arange(4096) % 2 == 0)
    assert obs.std(axis=0).min() > 0.9  # spread over the square (uniform: 1.15 before rejection)


def test_a_step_moves_0_08_in_its_direction():
    world = make_batch("flatworld", 9)
    world.reset(layouts=[FREE] * 9)
    obs, labels = world.step(np.arange(9))
    move = world.robot_xy() - (FREE.x, FREE.y)
    length = np.hypot(*move.T)
    np.testing.assert_allclose(length[:8], 0.08, atol=1e-12)
    assert length[8] == 0 and (labels == 0).all()
    heading = {n: tuple(np.sign(np.round(m, 9)).astype(int)) for n, m in zip(ACTION_NAMES, move)}
    assert heading["up"] == (0, 1) and heading["right"] == (1, 0) and heading["down"] == (0, -1)
    assert heading["left"] == (-1, 0) and heading["up-right"] == (1, 1)
    assert heading["down-right"] == (1, -1) and heading["up-left"] == (-1, 1)
    assert heading["down-left"] == (-1, -1) and heading["stay"] == (0, 0)
    np.testing.assert_allclose(abs(move[4]), 0.08 / np.sqrt(2), atol=1e-12)
    assert (obs == world.robot_xy().astype(np.float32)).all()


def test_leaving_the_square_fails():
    world = make_batch("flatworld", 3)
    world.reset(layouts=[FlatLayout(1.95, 1.5), FlatLayout(1.92, 1.5), FlatLayout(-1.5, -1.95)])
    obs, _ = world.step(np.array([1, 1, 2]))  # right, right (to the edge exactly), down
    assert world.failed().tolist() == [True, False, True]
    assert world.observation_space.contains(obs[0]) and world.observation_space.contains(obs[2])
    env = gym.make(ENV_ID)
    env.reset(seed=0, options={"layout": FlatLayout(-1.97, 0.0)})
    obs, reward, terminated, truncated, info = env.step(3)
    assert terminated and info["out_of_bounds"] and reward == 0.0 and not truncated
    assert "left the square" in env.unwrapped.world.render_ansi(0)


def test_batched_equals_single_equals_the_rule():
    seed, steps = 7, 300
    actions = np.random.default_rng(seed).integers(0, 9, size=(steps, 3))
    rule = deepltl_rule(seed, actions[:, 0])
    env = gym.make(ENV_ID)
    obs, info = env.reset(seed=seed)
    world = make_batch(ENV_ID, 3)
    bobs = world.reset(seed=seed)
    assert (bobs[0] == obs).all() and (world.robot_xy()[0] == rule[0][0]).all()
    assert info["propositions"] == frozenset() and env.observation_space.contains(obs)
    seen = set()
    for t, a in enumerate(actions, 1):
        obs, reward, terminated, truncated, info = env.step(int(a[0]))
        bobs, labels = world.step(a)
        pos, colours, out = rule[t]
        assert (bobs[0] == obs).all() and (world.robot_xy()[0] == pos).all()
        assert info["propositions"] == symbols_of(labels[0], PROPOSITIONS) == colours
        assert terminated == out == world.failed()[0] and reward == 0.0
        seen.add(colours)
        if terminated:
            break
    assert len(seen) > 1, "the walk should meet a circle"
    assert env.spec.max_episode_steps == world.max_episode_steps == 500


def test_check_env_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for mode in ("rgb_array", "ansi"):
            env = gym.make(ENV_ID, render_mode=mode)
            check_env(env.unwrapped)
            env.reset(seed=0)
            env.step(4)
            frame = env.render()
            if mode == "rgb_array":
                assert frame.shape == (256, 256, 3) and frame.dtype == np.uint8
                assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10
            else:
                assert isinstance(frame, str) and "@" in frame and "holds:" in frame
            env.close()


def test_layouts_checkpoints_and_pickles_repeat_the_future():
    actions = np.random.default_rng(0).integers(0, 9, size=(40, 4))
    a, b = make_batch(ENV_ID, 4), make_batch(ENV_ID, 4)
    assert (a.reset(seed=5) == b.reset(seed=5)).all()
    for act in actions[:10]:
        a.step(act)
    state = json.loads(json.dumps(a.state_dict()))  # plain data
    clone = pickle.loads(pickle.dumps(a))
    other = make_batch(ENV_ID, 4)
    other.load_state_dict(state)
    for act in actions[10:]:
        outs = [w.step(act) for w in (a, clone, other)]
        for o, lab in outs[1:]:
            assert (o == outs[0][0]).all() and (lab == outs[0][1]).all()
        for w in (a, clone, other):
            w.reset_where(w.failed() | (act == 8))
    assert all(a.get_layout(i) == other.get_layout(i) for i in range(4))
    # a replay re-creates the starts; a fixed batch resets to them again
    layouts = [a.get_layout(i) for i in range(4)]
    replay = make_batch(ENV_ID, 4)
    start = replay.reset(layouts=layouts)
    assert (start == np.array([(lay.x, lay.y) for lay in layouts], dtype=np.float32)).all()
    replay.step(np.zeros(4, dtype=np.int64))
    assert (replay.reset_where(np.ones(4, bool)) == start).all()
    with pytest.raises(ValueError, match="not in the square"):
        replay.reset(layouts=[FlatLayout(2.5, 0.0)] * 4)
    with pytest.raises(ValueError, match="envs for a batch of 3"):
        make_batch(ENV_ID, 3).load_state_dict(state)


def test_invalid_actions_are_refused():
    world = make_batch(ENV_ID, 2)
    with pytest.raises(RuntimeError, match="reset"):
        world.step(np.zeros(2, dtype=np.int64))
    world.reset(seed=0)
    for bad in ([0, 9], [-1, 0], [0.0, 1.0], [True, False]):
        with pytest.raises(ValueError, match=r"0\.\.8"):
            world.step(np.array(bad))
    with pytest.raises(ValueError, match="shape"):
        world.step(np.zeros(3, dtype=np.int64))
    world.step([8, 8])  # a list of ints is fine


def test_the_picture_and_trail():
    world = make_batch(ENV_ID, 1)
    world.reset(layouts=[FREE])
    for _ in range(20):
        world.step(np.array([2]))
    trail = world.trail(0)
    assert len(trail) == 21 and np.allclose(trail[0], (1.5, 1.5))
    img = world.render_rgb(0)
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8
    # the agent (black) sits at its position; the blue circle's centre is tinted blue
    px = 256 / 4.2
    row, col = int((2.1 - world.robot_xy()[0, 1]) * px), int((world.robot_xy()[0, 0] + 2.1) * px)
    assert (img[row, col] == 0).all()
    r, g, b = img[int(2.1 * px), int(2.2 * px)].astype(int)
    assert b > r + 50 and b > g + 50


def test_the_deepltl_task_sets_build():
    from fdo.logic import DEEPLTL_FLAT, DEEPLTL_FLAT_INFINITE, TASK_SETS
    from fdo.logic.ltl.automaton import to_automaton
    from fdo.logic.ltl.syntax import parse_ltl

    assert len(DEEPLTL_FLAT) == 5 and len(DEEPLTL_FLAT_INFINITE) == 3
    assert TASK_SETS["deepltl-flat"] == tuple("ltl:" + t for t in DEEPLTL_FLAT)
    assert TASK_SETS["deepltl-flat-infinite"] == tuple("ltl:" + t for t in DEEPLTL_FLAT_INFINITE)
    for text in DEEPLTL_FLAT:
        automaton = to_automaton(text, PROPOSITIONS, single_event=False)
        assert not automaton.rejecting(automaton.initial), text
    pytest.importorskip("spot")
    from fdo.logic.ltl.buchi import to_buchi

    for text in DEEPLTL_FLAT_INFINITE:
        assert to_buchi(parse_ltl(text), PROPOSITIONS, single_event=False, finite_ok=False)


def test_a_task_env_on_flatworld_reads_several_colours_at_one_step():
    from fdo.envs import make_task_env
    from fdo.logic import is_accepted

    env = make_task_env("flatworld", task="ltl:F (red & magenta)")
    env.reset(seed=0)
    env.unwrapped.world.reset(layouts=[FlatLayout(-1.45, 0.45)])  # outside both circles
    # right then up-right: into red (-1.4, 0.55) r 0.4 and magenta (-1.1, 1.1) r 0.5 at once
    for action in (4, 4, 4, 4, 4):
        _, _, terminated, _, info = env.step(action)
        if {"red", "magenta"} <= info["propositions"]:
            break
    assert {"red", "magenta"} <= info["propositions"]
    assert terminated and is_accepted(info["formula"]) and info["visits"] == 1


def test_the_step_bound_never_exceeds_a_real_path():
    """The lower bound (`fdo.envs.flat.bound`) against paths that do meet the subgoals: a
    walk straight at a point of each region, from 200 random starts."""
    from fdo.envs.flat.bound import step_lower_bound

    world = BatchedFlatWorld(1)
    rng = np.random.default_rng(0)
    targets = {"yellow": (-1.0, -1.2), ("magenta", "red"): (-1.3, 0.85), "orange": (-1.53, -0.5)}
    for _ in range(200):
        start = world._draw(rng, 1)[0]
        for goal, (tx, ty) in targets.items():
            pos, steps = start.copy(), 0
            want = {goal} if isinstance(goal, str) else set(goal)
            while not want <= symbols_of(label_masks(pos[None])[0], PROPOSITIONS):
                d = np.array([tx, ty]) - pos
                pos = pos + 0.08 * d / max(np.linalg.norm(d), 1e-9) * min(
                    1.0, np.linalg.norm(d) / 0.08
                )
                steps += 1
            bound = step_lower_bound(start, [[(goal,)]])
            assert 1 <= bound <= steps, (start, goal)
    # one circle's edge 0.8 away takes at least 10 steps; subgoals that never meet, None
    assert step_lower_bound(np.array([0.1, 1.6]), [[("blue",)]]) == 10
    assert step_lower_bound(np.array([1.5, 1.5]), [[(("red", "yellow"),)]]) is None
    assert step_lower_bound(np.array([1.5, 1.5]), [[]]) == 0


def test_the_evaluation_bounds_the_deepltl_tasks():
    from fdo.evaluate.zero_shot import task_sampler, yardstick_steps
    from fdo.logic import TASK_SETS

    world = make_batch("flatworld", 1)
    world.reset(layouts=[FlatLayout(-1.66, -1.05)])
    got = []
    for text in TASK_SETS["deepltl-flat"]:
        task = task_sampler(text, PROPOSITIONS, "flatworld")(np.random.default_rng(0))
        got.append(yardstick_steps(world, task))
    # yellow (-1, -1.2) r 0.3 is 0.38 away: task 5 meets it in 5 steps; the others are longer
    assert got[4] == 5 and all(g >= 5 for g in got) and got[0] > got[1]
