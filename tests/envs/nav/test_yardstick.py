"""The touring-discs lower bound on layouts whose shortest path is known."""

import numpy as np
import pytest

from fdo.envs.nav.layout import NavLayout
from fdo.envs.nav.yardstick import step_lower_bound, touring_bounds

COLOURS = ("green", "yellow", "blue")


def bounds(start, centres, r):
    lower, upper, _ = touring_bounds(start, np.array([centres], dtype=float), r)
    return lower[0], upper[0]


def test_collinear_zones_in_order_cost_the_distance_to_the_last_edge():
    lower, upper = bounds((0, 0), [(1, 0), (2, 0), (3, 0)], 0.25)
    assert lower == pytest.approx(2.75, abs=1e-9) and upper == pytest.approx(2.75, abs=1e-9)
    layout = NavLayout.make([(1, 0), (2, 0), (3, 0)], [0, 1, 2], 0.25)
    # 2.75 m at 0.03 m per step (the Point's 1.5 m/s over 0.02 s): 91.67 -> 92 steps.
    assert step_lower_bound(layout, [["green", "yellow", "blue"]], COLOURS) == 92


def test_a_zone_behind_another_costs_going_there_and_back():
    lower, upper = bounds((0, 0), [(2, 0), (1, 0)], 0.25)  # far one first, then back
    assert lower == pytest.approx(1.75 + 0.5, abs=1e-9) and upper - lower < 1e-9


def test_a_detour_off_the_line_matches_a_brute_force_over_the_circle():
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = rng.uniform(-2, 2, (2, 2))
        start, r = rng.uniform(-2, 2, 2), 0.3
        if min(np.hypot(*(a - start)), np.hypot(*(b - a))) < 2 * r + 0.05:
            continue
        theta = np.linspace(0, 2 * np.pi, 200_001)
        p = a + r * np.stack([np.cos(theta), np.sin(theta)], axis=1)
        brute = (np.hypot(*(p - start).T) + np.maximum(np.hypot(*(b - p).T) - r, 0)).min()
        lower, upper = bounds(start, [a, b], r)
        assert lower <= brute + 1e-9 and upper - lower < 1e-6 and brute - lower < 1e-6


def test_the_bound_takes_the_best_zone_of_each_colour_and_any_colour_of_a_set():
    layout = NavLayout.make([(3, 0), (-1, 0), (0, 2)], [0, 0, 1], 0.25, (0, 0))
    per_step = 0.03
    assert step_lower_bound(layout, [["green"]], COLOURS) == np.ceil(0.75 / per_step)
    assert step_lower_bound(layout, [[{"green", "yellow"}]], COLOURS) == 25
    two = step_lower_bound(layout, [["yellow"], ["green", "yellow"]], COLOURS)
    assert two == np.ceil(1.75 / per_step)  # the shorter of the two sequences
    assert step_lower_bound(layout, [["blue"]], COLOURS) is None
    assert step_lower_bound(layout, [[0, 0]], COLOURS) == 25  # the same zone twice is free
    assert step_lower_bound(layout, [["green"]], COLOURS, robot="car") == np.ceil(0.75 / 0.048)


def test_dropping_sequences_that_cannot_be_shortest_keeps_the_bound():
    """The bound over many zone sequences equals the least fully refined bound of them all,
    on random Nav2-like layouts (5 colours x 2 zones) and four-subgoal DNF-like tasks."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        centres = rng.uniform(-2.5, 2.5, (10, 2))
        layout = NavLayout.make(centres, np.repeat(np.arange(5), 2), 0.3, (0, 0))
        sequences = [list(rng.choice(5, 4, replace=False)) for _ in range(3)]
        every = []
        for seq in sequences:
            for pick in np.ndindex(*(2,) * len(seq)):
                zones = [2 * c + k for c, k in zip(seq, pick)]
                lower, _, _ = touring_bounds((0, 0), centres[zones][None], 0.3)
                every.append(lower[0])
        expected = int(np.ceil(min(every) / 0.03 - 1e-9))
        assert step_lower_bound(layout, [[int(c) for c in s] for s in sequences]) == expected
