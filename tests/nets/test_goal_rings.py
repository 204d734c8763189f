"""Goal rings: the subgoals' lidar rings as inputs of the continuous nets (``goal_planes``)."""

import numpy as np
import pytest
import torch

from fdo.agents import PPOAgent, load_agent, preset
from fdo.agents.options.ppo.agent import check_rings, ring_layout
from fdo.envs import make_batch
from fdo.nets.continuous import GaussianActor, GoalRings, OptionValue, VectorSequenceValue


def test_rings_pick_the_subgoal_colour_the_colours_it_allows_and_zeros_for_padding():
    k, bins, start = 3, 4, 2
    x = torch.zeros(1, start + k * bins + 1)
    rings = torch.tensor([[0.1, 0.9, 0.0, 0.0], [0.5, 0.0, 0.2, 0.0], [0.0, 0.3, 0.7, 0.4]])
    x[0, start : start + k * bins] = rings.reshape(-1)
    net = GoalRings((start, k, bins), 4)
    out = net(x, torch.tensor([[0, k + 0, 2, 2 * k]]))[0].reshape(4, bins)
    assert out[0].tolist() == pytest.approx(rings[0].tolist())
    assert out[1].tolist() == pytest.approx(rings[1:].amax(0).tolist())  # any but colour 0
    assert out[2].tolist() == pytest.approx(rings[2].tolist())
    assert out[3].abs().sum() == 0
    narrow = net(x, torch.tensor([[1]]))[0].reshape(4, bins)  # fewer columns than rings
    assert narrow[0].tolist() == pytest.approx(rings[1].tolist()) and narrow[1:].sum() == 0


def test_the_nets_read_the_leading_subgoals_rings_and_the_option_baseline_its_own_only():
    k, bins, dim = 2, 3, 2 + 2 * 3
    rings = (2, k, bins)
    actor = GaussianActor(dim, 2 * k, 2, perception=(8,), hidden=(8,), gcn_steps=1,
                          rings=rings, n_rings=2)  # fmt: skip
    critic = OptionValue(dim, 2 * k, perception=(8,), hidden=(8,), gcn_steps=1,
                         rings=rings, n_rings=2)  # fmt: skip
    v = VectorSequenceValue(dim, 2 * k, perception=(8,), hidden=(8,), gcn_steps=1,
                            rings=rings, n_rings=2)  # fmt: skip
    myopic = OptionValue(dim, 2 * k, use_future=False, perception=(8,), hidden=(8,),
                         rings=rings, n_rings=2)  # fmt: skip
    assert actor.rings.out_dim == critic.rings.out_dim == v.rings.out_dim == 2 * bins
    assert myopic.rings.out_dim == bins
    x = torch.rand(5, dim)
    goal, future = torch.zeros(5, dtype=torch.long), torch.ones(5, 2, dtype=torch.long)
    base = critic(x, goal, future)
    y = x.clone()
    y[:, 2 + bins : 2 + 2 * bins] += 1.0  # colour 1's ring only: xi[1] here
    assert not torch.allclose(critic(y, goal, future), base)  # the future's ring is read
    with pytest.raises(ValueError, match="ring layout"):
        OptionValue(dim, 2 * k, perception=(8,), hidden=(8,), n_rings=1)


def test_the_ring_layout_is_the_worlds_lidar():
    world = make_batch("fdo/PointLtl2-v0", 1)
    obs = world.reset(seed=0)
    start, k, bins = ring_layout("pointltl2")
    assert (k, bins) == (len(world.propositions), world.lidar_bins)
    assert world.observation_slices()["lidar"] == slice(start, start + k * bins)
    with pytest.raises(ValueError, match="do not fit"):
        check_rings((start, k, bins), obs.shape[1] - 5, k, "pointltl2")
    with pytest.raises(ValueError, match="do not fit"):
        check_rings((start, k + 1, bins), obs.shape[1], k, "pointltl2")


def test_an_agent_with_rings_exports_and_loads_back_the_same(tmp_path):
    config = preset("nav1-point", goal_planes=2, perception_hidden=(16,), hidden=(8,))
    world = make_batch("fdo/Nav1-Point-v0", 3)
    obs = world.reset(seed=1)
    agent = PPOAgent(config, world.observation_shape, 2, world.propositions)
    torch.save(agent.export(), tmp_path / "agent.pt")
    back = load_agent(tmp_path / "agent.pt")
    seq = np.array([[0, 1, 6, 6, 6, 6], [3, 6, 6, 6, 6, 6], [2, 0, 6, 6, 6, 6]])
    for a, b in zip(agent.act(obs, seq), back.act(obs, seq)):
        np.testing.assert_allclose(a, b)
    assert back.actor.rings is not None and back.v.rings.n == 2
