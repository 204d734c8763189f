"""The pseudo-lidar against geometry worked out by hand (Safety Gym's definition)."""

import numpy as np
import pytest

from fdo.envs.nav.layout import NavLayout
from fdo.envs.nav.lidar import pseudo_lidar
from fdo.envs.nav.world import BatchedNavWorld

N = 16
BIN = 2 * np.pi / N


def ring(*points, gain=1.0, max_dist=None, alias=True):
    ego = np.array(points, dtype=np.float64).reshape(1, -1, 2)
    groups = np.zeros((1, len(points)), dtype=np.int64)
    return pseudo_lidar(ego, groups, 1, N, gain, max_dist, alias)[0, 0]


def expected(**bins):
    out = np.zeros(N)
    for k, v in bins.items():
        out[int(k[1:])] = v
    return out


def test_dead_ahead_fills_bin_0_and_by_aliasing_bin_15():
    v = np.exp(-1.0)
    assert np.allclose(ring((1.0, 0.0)), expected(b0=v, b15=v), atol=1e-15)


def test_behind_fills_bin_8_and_bin_7():
    v = np.exp(-1.5)
    assert np.allclose(ring((-1.5, 0.0)), expected(b8=v, b7=v), atol=1e-15)


def test_exactly_on_a_bin_edge_belongs_to_the_upper_bin():
    v = np.exp(-2.0)  # 90 degrees left: the lower edge of bin 4 (4 * 22.5 degrees)
    assert np.allclose(ring((0.0, 2.0)), expected(b4=v, b3=v), atol=1e-15)


def test_aliasing_splits_towards_the_nearer_neighbour_as_written():
    angle, d = 1.25 * BIN, 0.7  # a quarter of the way into bin 1
    v = np.exp(-d)
    got = ring((d * np.cos(angle), d * np.sin(angle)))
    assert np.allclose(got, expected(b1=v, b2=0.25 * v, b0=0.75 * v), atol=1e-12)
    no_alias = ring((d * np.cos(angle), d * np.sin(angle)), alias=False)
    assert np.allclose(no_alias, expected(b1=v), atol=1e-15)


def test_a_bin_keeps_the_nearest_object_and_gain_and_linear_mode():
    got = ring((2.0, 0.01), (0.5, 0.001), gain=0.5)
    assert got[0] == pytest.approx(np.exp(-0.5 * np.hypot(0.5, 0.001)))
    linear = ring((1.0, 0.0), max_dist=4.0)
    assert linear[0] == pytest.approx(0.75) and linear[15] == pytest.approx(0.75)
    assert ring((5.0, 0.0), max_dist=4.0).max() == 0.0


def test_an_angle_just_below_zero_wraps_to_bin_0_not_past_the_end():
    got = ring((1.0, -1e-300))  # arctan2 -> -1e-300, mod 2 pi rounds to exactly 2 pi
    assert np.allclose(got, expected(b0=np.exp(-1.0), b15=np.exp(-1.0)))


def test_colours_get_their_own_rings_and_empty_slots_are_ignored():
    ego = np.array([[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]]])
    groups = np.array([[1, 0, -1]])
    out = pseudo_lidar(ego, groups, 2, N)
    assert out[0, 1, 0] > 0 and out[0, 1, 8] == 0 and out[0, 0, 8] > 0 and out[0, 0, 0] == 0
    assert out[0, :, 4].max() == 0  # the empty slot (group -1) is not seen


def test_the_world_turns_zones_into_the_robot_frame():
    world = BatchedNavWorld(1, colours=("green", "blue"), zones_per_colour=1)
    # Robot at (1, 1) facing +y; the green zone 2 m ahead of it, the blue one 1 m to its right.
    layout = NavLayout.make([(1.0, 3.0), (2.0, 1.0)], [0, 1], 0.25, (1.0, 1.0), np.pi / 2)
    obs = world.reset(layouts=[layout])[0]
    green, blue = obs[12 : 12 + N], obs[12 + N : 12 + 2 * N]
    assert green[0] == pytest.approx(np.exp(-2.0), rel=1e-6) and green[1] < 1e-6
    assert blue[12] == pytest.approx(np.exp(-1.0), rel=1e-6)  # 270 degrees: bin 12, on its edge
    assert blue[11] == pytest.approx(np.exp(-1.0), rel=1e-6)
    others = np.delete(obs[12:], [0, 15, N + 11, N + 12])
    assert others.max() < 1e-6  # the rotation's rounding leaves a hair of alias at most


def test_the_sorted_fast_path_equals_the_general_one():
    rng = np.random.default_rng(3)
    ego = rng.uniform(-3, 3, size=(5, 6, 2))
    groups = np.tile(np.repeat(np.arange(3), 2), (5, 1))  # sorted: the fast path
    perm = rng.permutation(6)
    shuffled = pseudo_lidar(ego[:, perm], groups[:, perm], 3, N)
    assert np.array_equal(pseudo_lidar(ego, groups, 3, N), shuffled)
