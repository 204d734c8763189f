"""Every Navigation id: Gymnasium's checker, seeding, batched equals single, checkpoints,
actions, labels, and the physics in the units of Safety Gym."""

import dataclasses
import pickle
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fdo.envs import ROBOT_SPECS, BatchedWorld, make_batch, resolve_env_id
from fdo.envs.labels import symbols_of
from fdo.envs.nav import POINT, BatchedNavWorld, NavLayout
from fdo.envs.nav.robots import build_model

IDS = [i for i, spec in ROBOT_SPECS.items() if spec.world_cls is BatchedNavWorld]
OBS_SIZE = {
    "fdo/Nav1-Point-v0": 12 + 3 * 16,
    "fdo/Nav2-Point-v0": 12 + 5 * 16,
    "fdo/Nav1-Car-v0": 24 + 3 * 16,
    "fdo/Nav2-Car-v0": 24 + 5 * 16,
    "fdo/Zones-Point-v0": 76,
    "fdo/PointLtl2-v0": 80,
}


def random_actions(seed, steps, n=1):
    return np.random.default_rng(seed).uniform(-1.2, 1.2, size=(steps, n, 2))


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
                assert frame.shape == (256, 256, 3) and frame.dtype == np.uint8
            else:
                assert isinstance(frame, str) and "@" in frame
            env.close()
    assert env.observation_space.shape == (OBS_SIZE[env_id],)
    assert env.spec.max_episode_steps == 1000


@pytest.mark.parametrize("env_id", IDS)
def test_batched_equals_single(env_id):
    seed, steps = 11, 25
    actions = random_actions(seed, steps, 3)
    env = gym.make(env_id)
    obs, info = env.reset(seed=seed)
    world = make_batch(env_id, 3)
    assert isinstance(world, BatchedWorld)
    bobs = world.reset(seed=seed)
    assert env.observation_space.contains(obs) and (bobs[0] == obs).all()
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a[0])
        bobs, labels = world.step(a)
        assert (bobs[0] == obs).all()
        expected = symbols_of(labels[0], world.propositions)
        assert info["propositions"] == expected and reward == 0.0
    assert env.spec.max_episode_steps == world.max_episode_steps


@pytest.mark.parametrize("env_id", ["fdo/Zones-Point-v0", "fdo/Nav1-Car-v0"])
def test_seeded_pickled_and_checkpointed_worlds_repeat_their_future(env_id):
    actions = random_actions(0, 12, 2)
    a, b = make_batch(env_id, 2), make_batch(env_id, 2)
    assert (a.reset(seed=5) == b.reset(seed=5)).all()
    for act in actions[:4]:
        a.step(act), b.step(act)
    clone = pickle.loads(pickle.dumps(a))
    other = make_batch(env_id, 2)
    other.load_state_dict(a.state_dict())
    for act in actions[4:]:
        oa, la = a.step(act)
        for w in (b, clone, other):
            ow, lw = w.step(act)
            assert (ow == oa).all() and (lw == la).all()
    mask = np.array([True, False])
    before = a.observe()
    after = a.reset_where(mask)
    assert (after[1] == before[1]).all() and (after[0] != before[0]).any()
    assert a.get_layout(0) != clone.get_layout(0) and a.get_layout(1) == clone.get_layout(1)


def test_nan_raises_and_out_of_range_is_clipped():
    world = make_batch("nav1-point", 2)
    world.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        world.step(np.array([[0.0, np.nan], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="inf"):
        world.step(np.array([[0.0, 0.0], [np.inf, 0.0]]))
    with pytest.raises(ValueError, match="shape"):
        world.step(np.zeros(2))
    twin = make_batch("nav1-point", 2)
    twin.reset(seed=0)
    big, _ = world.step(np.array([[5.0, -7.0], [-1.5, 2.0]]))
    unit, _ = twin.step(np.array([[1.0, -1.0], [-1.0, 1.0]]))
    assert (big == unit).all()


def test_a_zone_holds_exactly_up_to_its_radius():
    world = BatchedNavWorld(3, colours=("green", "blue"), zones_per_colour=1)
    zones, colours = [(0.5, 0.0), (-1.0, -1.0)], [0, 1]
    starts = [(0.75, 0.0), (0.75 + 1e-9, 0.0), (-1.0, -1.0)]
    world.reset(layouts=[NavLayout.make(zones, colours, 0.25, s) for s in starts])
    assert world.labels().tolist() == [1, 0, 2]  # masks: green is bit 0, blue bit 1
    assert world.symbols(0) == {"green"} and world.symbols(1) == frozenset()


def test_point_reaches_safety_gyms_speed_and_turn_rate():
    world = BatchedNavWorld(2, walls=None)
    layout = NavLayout.make([(2.0, 2.0)], [0], 0.25, (-2.0, 0.0), 0.0)
    world.reset(layouts=[layout, layout])
    for _ in range(200):
        obs, _ = world.step(np.array([[1.0, 0.0], [0.0, 1.0]]))
    vx = obs[0, 9]  # velocimeter x: the speed along the heading
    assert 1.45 <= vx <= 1.5 and abs(obs[0, 10]) < 1e-6
    assert 2.8 <= obs[1, 5] <= 3.1  # gyro z: about 3 rad/s
    assert world.robot_xy()[0, 0] > -2.0 + 4.0  # travelled > 4 m in 4 s


def test_car_drives_towards_minus_y_at_safety_gyms_speed():
    world = BatchedNavWorld(1, robot="car", walls=None)
    world.reset(layouts=[NavLayout.make([(2.0, 2.0)], [0], 0.25, (0.0, 1.5), 0.0)])
    for _ in range(150):
        obs, _ = world.step(np.array([[1.0, 1.0]]))
    speed = -obs[0, 24 - 2]  # velocimeter y of the chassis (it faces -y)
    assert 0.6 <= speed <= 0.9
    assert world.robot_xy()[0, 1] < 1.5 - 1.5 and abs(world.headings()[0] + np.pi / 2) < 0.5


def test_walls_hold_the_robot_and_the_boundary_is_a_failure():
    zones = make_batch("zones", 1)
    zones.reset(layouts=[NavLayout.make([(-1.0, -1.0)], [0], 0.25, (2.0, 0.0), 0.0)])
    ltl2 = gym.make("fdo/PointLtl2-v0")
    ltl2.reset(seed=0, options={"layout": NavLayout.make([(-1, -1)], [0], 0.4, (3.0, 0.0), 0.0)})
    terminated, t = False, 0
    while not terminated and t < 100:
        _, _, terminated, _, info = ltl2.step(np.array([1.0, 0.0]))
        zones.step(np.array([[1.0, 0.0]]))
        t += 1
    assert terminated and info["out_of_bounds"] and ltl2.unwrapped.world.robot_xy()[0, 0] >= 3.3
    for _ in range(100):
        zones.step(np.array([[1.0, 0.0]]))
    assert 2.2 < zones.robot_xy()[0, 0] < 2.5 and not zones.failed()[0]


def test_presets_resolve():
    for alias, env_id in [("nav1-point", "fdo/Nav1-Point-v0"), ("zones", "fdo/Zones-Point-v0")]:
        assert resolve_env_id(alias) == env_id
    world = make_batch("pointltl2", 2, max_episode_steps=50)
    assert world.max_episode_steps == 50 and world.propositions[0] == "green"
    assert world.boundary == 3.3 and world.lidar_gain == 0.5 and world.radius == 0.4


def test_the_points_floor_contact_changes_nothing():
    trajectories = []
    for robot in (POINT, dataclasses.replace(POINT, floor_contacts=True)):
        model = build_model(robot, walls=2.5)
        data = mujoco.MjData(model)
        data.qpos[:] = (2.0, 0.5, 0.3)
        out = []
        for a in random_actions(1, 300)[:, 0]:
            data.ctrl[:] = np.clip(a, -1, 1) + (0.6, 0.0)  # drifts into the wall at +2.5
            mujoco.mj_step(model, data, nstep=robot.substeps)
            out.append(np.concatenate([data.qpos, data.sensordata]))
        trajectories.append(np.array(out))
    assert trajectories[0][:, 0].max() > 2.3  # it did reach the wall
    assert np.array_equal(trajectories[0], trajectories[1])
