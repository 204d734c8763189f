"""The Letter world: layouts, egocentric observation, torus moves, speed-critical paths."""

import pickle

import numpy as np
import pytest

from fdo.envs import DOWN, LEFT, RIGHT, UP, BatchedLetterWorld, Layout, make_batch


def _world(rows, **kw):
    world = BatchedLetterWorld(num_envs=1, n=len(rows), **kw)
    world.reset(layouts=[Layout.from_text(rows, world.propositions)])
    return world


def test_generated_layouts_are_valid():
    for n, m, k, balanced in [
        (7, 10, 5, False),
        (7, 24, 12, True),
        (10, 16, 8, True),
        (4, 8, 3, False),
    ]:
        world = BatchedLetterWorld(num_envs=50, n=n, m=m, k=k, balanced=balanced)
        world.reset(seed=n + m)
        for b in range(world.num_envs):
            layout = world.get_layout(b)
            grid = layout.letter_array()
            counts = np.bincount(grid[grid >= 0], minlength=k)
            assert counts.sum() == m and counts.min() >= 1
            if balanced:
                assert counts.max() - counts.min() <= 1
            assert grid[layout.agent] == -1
            # every letter cell is reachable through empty cells (BFS on the torus)
            model = world.tabular(b)
            seen, frontier = {model.start}, [model.start]
            while frontier:
                s = frontier.pop()
                for t in model.next_state[s]:
                    if t not in seen:
                        seen.add(int(t))
                        if model.label[t] < 0:
                            frontier.append(int(t))
            assert all(s in seen for s in np.flatnonzero(model.label >= 0))


def test_bad_sizes_name_the_parameter():
    with pytest.raises(ValueError, match="m"):
        BatchedLetterWorld(n=3, m=9, k=2)
    with pytest.raises(ValueError, match="m"):
        BatchedLetterWorld(n=7, m=3, k=5)
    with pytest.raises(ValueError, match="k"):
        BatchedLetterWorld(k=30, m=40, n=9)
    with pytest.raises(ValueError, match="dense"):
        BatchedLetterWorld(n=3, m=8, k=2).reset(seed=0)


def test_egocentric_centring_and_torus_wrap():
    world = _world(["a....", ".....", ".....", ".....", "...b@"], k=2)
    obs = world.observe()[0]
    assert obs.shape == (2, 5, 5) and obs.dtype == np.uint8
    # agent (4, 4) sits at the centre (2, 2); 'b' is one cell to its left
    assert obs[1, 2, 1] == 1 and obs[1].sum() == 1
    # 'a' at (0, 0) is one down-right of the agent across both edges
    assert obs[0, 3, 3] == 1 and obs[0].sum() == 1
    _, labels = world.step(np.array([RIGHT]))  # wraps to (4, 0)
    assert labels[0] == 0 and world.tabular(0).positions[world.tabular(0).start].tolist() == [4, 0]
    _, labels = world.step(np.array([DOWN]))  # wraps to (0, 0): 'a'
    assert labels[0] == 1 and world.symbols(0) == frozenset({"a"})  # the mask of letter 0
    obs, labels = world.step(np.array([UP]))
    _, labels = world.step(np.array([LEFT]))
    assert world.tabular(0).positions[world.tabular(0).start].tolist() == [4, 4]
    assert (world.observe()[0] == world.tabular(0).observe([world.tabular(0).start])[0]).all()


@pytest.mark.parametrize("n", [7, 20])  # table and tiled-window observation paths
def test_observation_paths_agree_with_rolling(n):
    world = BatchedLetterWorld(num_envs=3, n=n, m=12, k=4)
    world.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, _ = world.step(rng.integers(0, 4, size=3))
        for b in range(3):
            layout = world.get_layout(b)
            grid = layout.letter_array()
            onehot = (grid[None] == np.arange(4)[:, None, None]).astype(np.uint8)
            model = world.tabular(b)
            r, c = model.positions[model.start]
            expected = np.roll(onehot, (n // 2 - r, n // 2 - c), axis=(1, 2))
            assert (obs[b] == expected).all()


def test_seeded_determinism_pickling_and_reset_where():
    a, b = make_batch("letter", 8), make_batch("letter", 8)
    oa, ob = a.reset(seed=5), b.reset(seed=5)
    assert (oa == ob).all()
    actions = np.random.default_rng(1).integers(0, 4, size=(30, 8))
    c = pickle.loads(pickle.dumps(a))
    for act in actions:
        (o1, l1), (o2, l2) = a.step(act), c.step(act)
        assert (o1 == o2).all() and (l1 == l2).all()
    before = [a.get_layout(i) for i in range(8)]
    mask = np.zeros(8, dtype=bool)
    mask[[1, 4]] = True
    obs = a.reset_where(mask)
    assert obs.shape == (8, 5, 7, 7)
    for i in range(8):
        assert (a.get_layout(i) == before[i]) == (not mask[i])


@pytest.mark.parametrize("env", ["letter", "letter15"])
def test_a_pickled_world_sees_the_layouts_it_installs_after_loading(env):
    """Large maps draw views from a sliding-window *view* of the tiled map; a copy of it frozen
    by pickling hid every layout installed after a resume (a 15x15 run collapsed)."""
    a = make_batch(env, 4)
    a.reset(seed=3)
    b = pickle.loads(pickle.dumps(a))
    mask = np.array([True, False, True, False])
    oa, ob = a.reset_where(mask), b.reset_where(mask)
    assert (oa == ob).all()
    fresh = make_batch(env, 1)
    for i in np.flatnonzero(mask):
        first = fresh.reset(layouts=[b.get_layout(i)])[0]
        assert (ob[i] == first).all(), "the observation shows the layout now installed"


def test_fixed_layouts_are_reinstalled():
    world = make_batch("letter", 2)
    world.reset(seed=0)
    fixed = [world.get_layout(0), world.get_layout(1)]
    start = world.observe()
    world.reset(layouts=fixed)
    world.step(np.array([0, 1]))
    assert (world.reset_where(np.array([True, True])) == start).all()
    with pytest.raises(ValueError):
        world.reset(layouts=fixed[:1])
