"""Algorithm 2 in the Navigation world: the lidar read back, the robot's motion model, the way
round a zone, and the shield keeping a straight-driving option out of a zone to avoid."""

from pathlib import Path

import numpy as np
import pytest
import torch

from fdo.agents import PPOAgent, preset
from fdo.envs import make_batch
from fdo.envs.nav import NavLayout
from fdo.envs.nav.lidar import decode_lidar, ego_xy, pseudo_lidar
from fdo.envs.nav.senses import world_pose
from fdo.evaluate.zero_shot import (
    draw_episode,
    episode_seed,
    evaluate,
    make_policy,
    run_episodes,
    task_sampler,
    yardstick_steps,
)
from fdo.logic import Literal, parse_task
from fdo.planner import PlannerConfig
from fdo.planner.continuous import ContinuousOptionPlanner, MotionModel, waypoint

NAV1 = "fdo/Nav1-Point-v0"


def test_decode_lidar_finds_isolated_objects():
    rng = np.random.default_rng(0)
    for alias in (True, False):
        ego = rng.uniform(-2, 2, (200, 1, 2))
        rings = pseudo_lidar(ego, np.zeros((200, 1), dtype=np.int64), 1, 16, 1.0, None, alias)
        points, found = decode_lidar(rings[:, 0], 1.0, None, alias)
        assert found.sum(axis=1).min() >= 1
        err = [np.hypot(*(points[b][found[b]] - ego[b, 0]).T).min() for b in range(200)]
        bound = 1e-6 if alias else np.pi / 16 * 2.9  # half a bin of angle at the farthest
        assert max(err) < bound


def test_decode_lidar_reads_the_worlds_near_zones():
    world = make_batch(NAV1, 100)
    obs = world.reset(seed=3)
    sl = world.observation_slices()
    rings = obs[:, sl["lidar"]].reshape(100, 3, world.lidar_bins)
    points, found = decode_lidar(rings, world.lidar_gain)
    pos, mat = world.robot_frame()
    centres, colours = world.zones()
    ego = ego_xy(pos, mat, centres)
    errors = []
    for b in range(100):
        for z in range(centres.shape[1]):
            if np.hypot(*ego[b, z]) < 1.2:  # the zones that matter to the shield
                seen = points[b, colours[b, z]][found[b, colours[b, z]]]
                errors.append(np.hypot(*(seen - ego[b, z]).T).min())
    assert len(errors) > 20 and np.percentile(errors, 95) < 0.05


def test_observation_slices_cover_the_observation():
    for env in (NAV1, "fdo/PointLtl2-v0", "fdo/Nav1-Car-v0"):
        world = make_batch(env, 1)
        sl = world.observation_slices()
        ends = sorted((s.start, s.stop) for s in sl.values())
        assert ends[0][0] == 0 and ends[-1][1] == world.observation_shape[0]
        assert all(a[1] == b[0] for a, b in zip(ends, ends[1:]))
        assert sl["lidar"].stop - sl["lidar"].start == len(world.propositions) * 16


def test_world_pose_reads_position_and_heading_from_walls_and_compass():
    world = make_batch("fdo/PointLtl2-v0", 50)
    obs = world.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(30):  # somewhere else, turned
        obs, _ = world.step(rng.uniform(-1, 1, (50, 2)))
    sl = world.observation_slices()
    pos, yaw = world_pose(obs, sl["walls"], sl["magnetometer"])
    true_pos, mat = world.robot_frame()
    true_yaw = np.arctan2(mat[:, 1, 0], mat[:, 0, 0])
    assert np.abs(pos - true_pos[:, :2]).max() < 1e-3
    assert np.abs(np.angle(np.exp(1j * (yaw - true_yaw)))).max() < 0.01  # float32 sensors


def test_motion_model_drives_forward_and_turns_the_right_way():
    model = MotionModel.fit(NAV1)
    still = np.zeros((3, 3))
    paths = model.paths(still, np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), 30)
    ahead, in_place, left = paths[:, -1]
    assert ahead[0] > 0.3 and abs(ahead[1]) < 0.05  # forward is the Point's +x
    assert np.hypot(*in_place) < 0.05  # (0, 1) only turns
    assert left[1] > 0.1  # (1, 1) curves counter-clockwise, to the robot's left


def test_waypoint_goes_straight_when_clear_and_round_a_disc_in_the_way():
    goal = np.array([2.0, 0.0])
    assert np.array_equal(waypoint(goal, np.array([[1.0, 1.0]]), 0.4), goal)
    way = waypoint(goal, np.array([[1.0, 0.05]]), 0.4)
    d = np.hypot(1.0, 0.05)
    assert np.hypot(*way) == pytest.approx(np.sqrt(d**2 - 0.4**2))
    assert way[1] < 0  # the disc sits left of the line, so round its right
    # the way is tangent: the segment to it never enters the disc
    t = np.linspace(0, 1, 200)[:, None] * way
    assert np.hypot(*(t - [1.0, 0.05]).T).min() >= 0.4 - 1e-9


class StraightDriver(PPOAgent):
    """An 'option' that turns towards the nearest zone of its subgoal's colour (read from its
    lidar) and drives straight at it, blind to every other zone."""

    def features(self, obs):
        return torch.as_tensor(np.asarray(obs), dtype=torch.float32)

    def distribution(self, x, sequences):
        obs = x.numpy()
        goal = np.asarray(sequences)[:, 0]
        rings = obs[:, self.lidar].reshape(len(obs), -1, 16)
        points, found = decode_lidar(rings[np.arange(len(obs)), goal], 1.0)
        dist = np.where(found, np.hypot(points[..., 0], points[..., 1]), np.inf)
        target = points[np.arange(len(obs)), dist.argmin(axis=1)]
        error = np.arctan2(target[:, 1], target[:, 0])
        mean = np.stack([np.clip(np.cos(error), 0, 1), np.clip(2 * error, -1, 1)], axis=1)
        return torch.as_tensor(mean, dtype=torch.float32), torch.full_like(
            torch.as_tensor(mean), 1e-3
        )


def straight_driver() -> StraightDriver:
    world = make_batch(NAV1, 1)
    agent = StraightDriver(preset("nav1-point"), world.observation_shape, 2, world.propositions)
    agent.lidar = world.observation_slices()["lidar"]
    return agent


def blocked_layout(shift: float) -> NavLayout:
    """The robot at the origin facing +x, green 1.6 m ahead, blue half-way and just off the
    line (``shift``), yellow out of the way."""
    zones = [(1.6, 0.0), (-1.8, 1.8), (-1.8, -1.8), (1.8, 1.8), (0.8, shift), (-1.8, 0.0)]
    return NavLayout(
        robot=(0.0, 0.0),
        heading=0.0,
        zones=tuple(zones),
        colours=(0, 0, 1, 1, 2, 2),
        radius=0.25,
    )


@pytest.mark.parametrize("shift", [0.05, -0.1])
def test_the_shield_keeps_a_straight_option_out_of_the_zone_to_avoid(shift):
    agent = straight_driver()
    task = parse_task("!blue U green", agent.propositions)
    layouts = [blocked_layout(shift)] * 2
    outcomes = {}
    for avoid in (False, True):
        planner = ContinuousOptionPlanner(agent, NAV1, PlannerConfig(avoid_unsafe=avoid))
        steps, success, _ = run_episodes(agent, NAV1, layouts, [task] * 2, planner)
        outcomes[avoid] = (bool(success[0]), planner.formulas[0], planner.shielded)
    assert outcomes[False][0] is False and str(outcomes[False][1]) == "false"
    assert outcomes[True][0] is True and outcomes[True][2] > 0


def test_the_shield_keeps_a_robot_inside_the_boundary_which_ends_it_unshielded():
    world = make_batch("fdo/PointLtl2-v0", 1)
    config = preset("nav1-point", env="fdo/PointLtl2-v0")
    agent = PPOAgent(config, world.observation_shape, 2, world.propositions)
    with torch.no_grad():  # full speed ahead, whatever it sees
        agent.actor.mean.weight.zero_()
        agent.actor.mean.bias.copy_(torch.tensor([5.0, 0.0]))
    layout = NavLayout(
        robot=(2.0, 0.0),
        heading=0.0,
        zones=((-1.5, -1.5), (-1.5, 1.5), (1.5, 1.5), (1.5, -1.5))
        + ((0, 1.5), (0, -1.5), (-1.5, 0), (0, 0)),
        colours=(0, 0, 1, 1, 2, 2, 3, 3),
        radius=0.4,
    )
    task = parse_task("ltl:F magenta", agent.propositions)
    outcomes = {}
    for avoid in (False, True):
        planner = ContinuousOptionPlanner(
            agent, "fdo/PointLtl2-v0", PlannerConfig(stochastic=False, avoid_unsafe=avoid)
        )
        planner.reset([task])
        action = planner.act(world.reset(layouts=[layout]))
        assert action.shape == (1, 2) and np.abs(action).max() <= 1.0
        steps, success, _ = run_episodes(agent, "fdo/PointLtl2-v0", [layout], [task], planner)
        outcomes[avoid] = (int(steps[0]), str(planner.formulas[0]), planner.shielded)
    assert outcomes[False][1] == "false" and outcomes[False][0] < 200  # out of bounds
    assert outcomes[True][1] != "false" and outcomes[True][0] > 500 and outcomes[True][2] > 0


def test_evaluation_in_a_navigation_world_scores_against_the_yardstick():
    world = make_batch(NAV1, 1)
    world.reset(seed=0)
    task = parse_task("green ; blue", world.propositions)
    bound = yardstick_steps(world, task)
    assert 1 <= bound <= 1000
    agent = straight_driver()
    records = evaluate(agent, NAV1, "green ; (yellow | blue)", episodes=3, seed=1)
    assert len(records) == 3
    for r in records:
        assert r.optimal_steps >= 1 and r.outcome in ("success", "falsified", "timeout")
        assert 0 <= r.optimality <= 1
    assert any(r.success for r in records)


def test_continuous_planner_refuses_grid_settings():
    agent = straight_driver()
    with pytest.raises(ValueError, match="grid agents"):
        ContinuousOptionPlanner(agent, NAV1, PlannerConfig(symmetric=True))
    with pytest.raises(ValueError, match="grid agents"):
        ContinuousOptionPlanner(agent, NAV1, PlannerConfig(kappa=0.5))
    with pytest.raises(ValueError, match="shield_horizon"):
        PlannerConfig(shield_horizon=0)


@pytest.mark.parametrize("use_value", [True, False])
def test_the_planner_ranks_by_v_by_the_first_options_critic_or_by_their_mean(use_value):
    world = make_batch(NAV1, 4)
    agent = PPOAgent(
        preset("nav1-point", use_value=use_value), world.observation_shape, 2, world.propositions
    )
    obs = world.reset(seed=3)
    world.close()
    space = agent.space
    g, b, y = (Literal(p) for p in agent.propositions[:3])
    seqs = np.stack(
        [space.encode(s, 3) for s in [(g,), (b, y), (y, g, b), (Literal(g.name, True), b)]]
    )
    scores = {}
    for score in ("v", "q", "mean"):
        planner = ContinuousOptionPlanner(agent, NAV1, PlannerConfig(score=score))
        scores[score] = planner._values(obs, seqs)
    first = agent.first_option_value(obs, seqs).numpy()
    # the first option's critic under the rest of the sequence, V_{xi[0]}(s; xi[1:])
    np.testing.assert_allclose(first, agent.option_value(obs, seqs).numpy(), rtol=1e-6)
    # the planner computes each row as alone (fdo.nets.rows): the same sums in another order
    close = dict(rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(scores["q"], first, **close)
    if use_value:  # V and the option critic are different nets: the three rankings differ
        v = agent.sequence_value(obs, seqs).numpy()
        np.testing.assert_allclose(scores["v"], v, **close)
        assert not np.allclose(v, first)
        np.testing.assert_allclose(scores["mean"], 0.5 * (v + first), rtol=1e-5, atol=1e-6)
    else:  # without V every score is the first option's critic
        np.testing.assert_allclose(scores["v"], first, **close)
        np.testing.assert_allclose(scores["mean"], first, **close)


@pytest.mark.parametrize("squash", ["clip", "tanh"])
def test_the_planner_hands_the_world_the_squashed_mean(squash):
    world = make_batch(NAV1, 2)
    agent = PPOAgent(
        preset("nav1-point", action_squash=squash), world.observation_shape, 2, world.propositions
    )
    with torch.no_grad():
        agent.actor.mean.weight.zero_()
        agent.actor.mean.bias.copy_(torch.tensor([0.5, -2.0]))
    planner = ContinuousOptionPlanner(agent, NAV1, PlannerConfig(stochastic=False))
    planner.reset([parse_task("green", agent.propositions)] * 2)
    action = planner.act(world.reset(seed=0))
    expected = np.tanh([0.5, -2.0]) if squash == "tanh" else [0.5, -1.0]
    np.testing.assert_allclose(action, [expected] * 2, rtol=1e-6)


def _acted(agent, drawn, seeds):
    """Run the episodes ``drawn`` (layout, task) as one batch; each episode's actions while live."""
    config = PlannerConfig.from_dict(agent.planner) if agent.planner else PlannerConfig()
    planner = make_policy(agent, config, "fdo/PointLtl2-v0")
    acts, orig = [[] for _ in drawn], planner.act

    def act(obs):
        live, a = ~planner.done, orig(obs)
        for b in np.flatnonzero(live):
            acts[b].append(a[b].tolist())
        return a

    planner.act = act
    steps, success, _ = run_episodes(agent, "fdo/PointLtl2-v0", [d[0] for d in drawn],
                                     [d[1] for d in drawn], planner, seeds=seeds)  # fmt: skip
    return list(zip(steps.tolist(), success.tolist())), acts


def test_an_episode_acts_the_same_alone_and_in_a_batch():
    """The shipped PointLtl2 agent with its shield: each episode's every action, alone and in a
    batch of three, is the same to the last bit (`fdo.nets.rows`), so its result is the same
    and an evaluated episode replays alone (`fdo solve --replay`). Before rows were computed
    apart, the second of these took 223 steps alone and 328 in a batch of two."""
    from fdo.agents import load_agent

    torch.set_num_threads(1)
    agent = load_agent(Path(__file__).resolve().parents[2] / "checkpoints" / "pointltl2.pt")
    seeds = [episode_seed(1001, i) for i in range(3)]
    sample = task_sampler("deepltl-zones", agent.space.propositions)
    drawn = [draw_episode("fdo/PointLtl2-v0", s, sample)[:2] for s in seeds]
    together, acts_together = _acted(agent, drawn, seeds)
    for b in range(3):
        alone, acts_alone = _acted(agent, drawn[b : b + 1], seeds[b : b + 1])
        assert alone == together[b : b + 1]
        assert acts_alone == acts_together[b : b + 1]
    assert [len(a) for a in acts_together] == [s for s, _ in together]
