"""Random placement keeps Safety Gym's keep-out distances."""

import numpy as np
import pytest

from fdo.envs import make_batch
from fdo.envs.nav.layout import NavLayout, place_layout


@pytest.mark.parametrize("env_id", ["nav2-point", "pointltl2"])
def test_keepouts_hold_on_many_layouts(env_id):
    world = make_batch(env_id, 1)
    rng = np.random.default_rng(0)
    for _ in range(200):
        layout = world.generate_layout(rng)
        zones = layout.zone_array()
        assert len(zones) == len(world.zone_colours) and np.abs(zones).max() <= 2.5 - 0.55
        gaps = np.hypot(*(zones[:, None] - zones[None]).transpose(2, 0, 1))
        assert gaps[~np.eye(len(zones), dtype=bool)].min() >= 1.1
        to_robot = np.hypot(*(zones - layout.robot).T)
        assert to_robot.min() >= 0.95 and max(map(abs, layout.robot)) <= 2.1
        assert 0 <= layout.heading < 2 * np.pi


def test_placement_is_seeded_and_round_trips_as_plain_data():
    a = place_layout(np.random.default_rng(4), [0, 0, 1, 1], 0.3)
    b = place_layout(np.random.default_rng(4), [0, 0, 1, 1], 0.3)
    assert a == b and NavLayout.from_dict(a.to_dict()) == a
    with pytest.raises(ValueError, match="too dense"):
        place_layout(np.random.default_rng(0), [0] * 40, 0.3, max_restarts=20)
