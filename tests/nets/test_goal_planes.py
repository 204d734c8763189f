"""Goal planes: subgoals drawn as observation planes (``goal_planes``)."""

import numpy as np
import pytest
import torch

from fdo.agents import DQNAgent, load_agent, preset
from fdo.agents.options.dqn.trainer import DQNTrainer
from fdo.envs import make_batch
from fdo.nets.critics import GoalPlanes, OptionCritic, SequenceValue


def test_planes_mark_the_cells_that_satisfy_each_subgoal():
    k = 3
    obs = torch.zeros(1, 1 + k, 4, 4)  # channel 0 is something else, letters in 1..3
    obs[0, 1, 0, 0] = obs[0, 2, 1, 1] = obs[0, 3, 2, 2] = 1
    planes = GoalPlanes((1, 2, 3), 2 * k)
    # a, !a, c, padding
    out = planes(obs, torch.tensor([[0, k + 0, 2, 2 * k]]))[0]
    assert out.shape == (4, 4, 4)
    assert out[0].nonzero().tolist() == [[0, 0]]
    assert out[1].nonzero().tolist() == [[1, 1], [2, 2]]  # any letter but a
    assert out[2].nonzero().tolist() == [[2, 2]]
    assert out[3].sum() == 0
    with pytest.raises(ValueError, match="letter channels"):
        GoalPlanes((1, 2), 2 * k)


@pytest.mark.parametrize("env", ["fdo/Letter-v0", "fdo/RoomEgo-v0"])
def test_worlds_name_their_letter_channels(env):
    world = make_batch(env, 4)
    obs = world.reset(seed=0)
    layout = world.get_layout(0).letter_array()
    for i, ch in enumerate(world.letter_channels):
        assert obs[0, ch].sum() == (layout == i).sum()  # every copy of letter i is on the view


def test_critics_see_their_leading_subgoals():
    obs = torch.zeros(2, 5, 7, 7)
    obs[:, 0, 3, 4] = 1  # letter a just right of the centre
    q = OptionCritic((5, 7, 7), 10, 4, goal_planes=2, letter_channels=tuple(range(5)))
    v = SequenceValue((5, 7, 7), 10, goal_planes=3, letter_channels=tuple(range(5)))
    assert q.perception.net[0].in_channels == 7 and v.perception.net[0].in_channels == 8
    goal, future = torch.tensor([0, 1]), torch.tensor([[1], [0]])  # a;b against b;a
    out = q(obs, goal, future)
    assert out.shape == (2, 4) and not torch.allclose(out[0], out[1])
    assert v(obs, torch.tensor([[0, 1], [10, 10]]))[1] == 0  # V(s; empty) = 0 still
    myopic = OptionCritic((5, 7, 7), 10, 4, use_future=False, goal_planes=3,
                          letter_channels=tuple(range(5)))  # fmt: skip
    assert myopic.n_planes == 1


def test_goal_plane_agent_trains_and_round_trips(tmp_path):
    c = preset(
        "letter", goal_planes=2, total_steps=2000, num_envs=8, learning_starts=300,
        buffer_size=3000, batch_size=32, v_batch_size=16, q_update_every=8, v_update_every=8,
        gcn_steps=1, n_candidates=2, max_level=2,
    )  # fmt: skip
    t = DQNTrainer(c)
    while t.stats.env_steps < 600:
        t.step()
    assert t.stats.updates > 0 and np.isfinite(t.stats.critic_loss)
    torch.save(t.agent.export(), tmp_path / "agent.pt")
    back = load_agent(tmp_path / "agent.pt")
    assert isinstance(back, DQNAgent)
    seq = np.array([[0, 1, 10], [2, 10, 10]])
    obs = t.obs[:2]
    with torch.no_grad():
        assert torch.equal(back.q_values(obs, seq), t.agent.q_values(obs, seq))
        assert torch.equal(back.sequence_value(obs, seq), t.agent.sequence_value(obs, seq))
