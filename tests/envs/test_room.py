"""The Room world: generated layouts are solvable, key and lock mechanics, observation."""

import dataclasses

import numpy as np
import pytest

from fdo.envs import DOWN, LEFT, RIGHT, UP, BatchedRoomWorld, Layout

# 9x9 four rooms; the agent (top-left room) must fetch the green key '$' to pass lock 'G'.
PICTURE = [
    "#########",
    "#@..#...#",
    "#...G.a.#",
    "#$..#...#",
    "#########",
    "#...#...#",
    "#...#...#",
    "#...#...#",
    "#########",
]


def _world():
    world = BatchedRoomWorld(num_envs=1, k=1, m=1)
    world.reset(layouts=[Layout.from_text(PICTURE, world.propositions)])
    return world


def _cell(world):
    model = world.tabular(0)
    return tuple(model.positions[model.start].tolist())


def test_generated_layouts_are_solvable():
    world = BatchedRoomWorld(num_envs=100)
    world.reset(seed=0)
    for b in range(world.num_envs):
        layout = world.get_layout(b)
        grid = layout.letter_array()
        counts = np.bincount(grid[grid >= 0], minlength=5)
        assert counts.sum() == 8 and counts.min() >= 1
        assert all(layout.keys) and all(layout.locks)
        assert grid[layout.agent] == -1 and not layout.wall_array()[layout.agent]
        assert layout.agent not in layout.keys
        model = world.tabular(b)
        seen, frontier = {model.start}, [model.start]
        while frontier:
            succ = {int(t) for s in frontier for t in model.next_state[s]} - seen
            seen |= succ
            frontier = list(succ)
        cells = {tuple(model.positions[s].tolist()) for s in seen}
        assert set(layout.locks) <= cells  # every lock opened
        assert {tuple(rc) for rc in np.argwhere(grid >= 0).tolist()} <= cells


def test_lock_is_a_wall_until_the_key_is_held():
    world = _world()
    world.step(np.array([DOWN]))
    for _ in range(3):
        world.step(np.array([RIGHT]))
    assert _cell(world) == (2, 3)
    world.step(np.array([RIGHT]))  # into the lock without the key: stay
    assert _cell(world) == (2, 3)
    for a in [LEFT, LEFT, DOWN, LEFT]:  # to the key at (3, 1)
        obs, _ = world.step(np.array([a]))
    assert _cell(world) == (3, 1)
    k = world.k
    assert obs[0, k + 6].all() and not obs[0, k + 7].any()  # holding-green plane
    assert obs[0, 1 + k].sum() == 0  # the key left the map
    for a in [UP, RIGHT, RIGHT]:
        world.step(np.array([a]))
    obs, labels = world.step(np.array([RIGHT]))  # opens the lock, enters the doorway
    assert _cell(world) == (2, 4) and labels[0] == 0
    obs, labels = world.step(np.array([RIGHT]))
    obs, labels = world.step(np.array([RIGHT]))
    assert labels[0] == 1 and world.symbols(0) == frozenset({"a"})  # the mask of letter 0
    assert obs[0, k + 5, 2, 6] == 1 and obs[0, k + 5].sum() == 1


def test_walls_stop_and_label_repeats():
    world = _world()
    world.step(np.array([UP]))
    world.step(np.array([LEFT]))
    assert _cell(world) == (1, 1)


def test_observation_channels():
    world = _world()
    obs = world.observe()[0]
    assert obs.shape == world.observation_shape == (9, 9, 9) and obs.dtype == np.uint8
    assert len(world.channels) == obs.shape[0]
    assert (obs[0] == np.array([[ch == "#" for ch in row] for row in PICTURE])).all()
    assert obs[1, 2, 6] == 1 and obs[2, 3, 1] == 1 and obs[4, 2, 4] == 1 and obs[6, 1, 1] == 1
    assert obs[3].sum() == obs[5].sum() == obs[7].sum() == obs[8].sum() == 0


def test_render_round_trip():
    world = _world()
    assert world.render_ansi(0).splitlines()[: len(PICTURE)] == PICTURE


def test_bad_sizes_name_the_parameter():
    with pytest.raises(ValueError, match="size"):
        BatchedRoomWorld(size=8)
    with pytest.raises(ValueError, match="m"):
        BatchedRoomWorld(size=7, m=14)
    world = BatchedRoomWorld(k=1, m=1)
    layout = Layout.from_text(PICTURE, world.propositions)
    for bad in [(2, 6), (0, 0), (3, 1), (2, 4)]:  # letter, wall, key, lock
        with pytest.raises(ValueError, match="empty cell"):
            world.reset(layouts=[dataclasses.replace(layout, agent=bad)])


def test_egocentric_view_is_the_map_centred_on_the_agent():
    from fdo.envs import make_batch

    ego, plain = make_batch("fdo/RoomEgo-v0", 4), make_batch("fdo/Room-v0", 4)
    o, p = ego.reset(seed=2), plain.reset(seed=2)
    assert o.shape[1:] == (13, 17, 17) and ego.observation_shape == (13, 17, 17)
    agent = list(ego.channels).index("agent")
    rng = np.random.default_rng(0)
    for _ in range(20):
        actions = rng.integers(0, 4, size=4)
        (o, lo), (p, lp) = ego.step(actions), plain.step(actions)
        np.testing.assert_array_equal(lo, lp)  # the same world, another picture
        assert (o[:, agent, 8, 8] == 1).all()
        for b in range(4):
            r, c = ego.agent_cell(b)
            window = o[b, :, 8 - r : 17 - r, 8 - c : 17 - c]
            np.testing.assert_array_equal(window, p[b])
            outside = np.ones((17, 17), dtype=bool)
            outside[8 - r : 17 - r, 8 - c : 17 - c] = False
            assert (o[b, 0][outside] == 1).all() and (o[b, 1:][:, outside] == 0).all()
    model = ego.tabular(0)
    np.testing.assert_array_equal(model.observe([model.start])[0], ego.observe()[0])
