"""Subgoals of several propositions at once (assignments): the subgoal set's tokens, what
reaches them, the training draw, hindsight relabelling over them, and an agent file that keeps
them."""

import numpy as np
import pytest

from fdo.agents.options.rows import hindsight_sequence, walk
from fdo.agents.options.subgoals import SubgoalSpace, world_assignments
from fdo.envs.flat import ASSIGNMENTS, PROPOSITIONS
from fdo.envs.labels import mask_of
from fdo.logic import Conjunction, Literal, subgoal_of

SPACE = SubgoalSpace(PROPOSITIONS, world_assignments(ASSIGNMENTS))


def test_flatworld_has_five_assignments_after_its_literals():
    assert SPACE.assignments == (
        ("aqua", "blue"),
        ("aqua", "blue", "green"),
        ("aqua", "green"),
        ("blue", "green"),
        ("magenta", "red"),
    )
    assert SPACE.n == 2 * 7 + 5 and SPACE.pad == SPACE.n
    for j, names in enumerate(SPACE.assignments):
        token = SPACE.index(Conjunction(names))
        assert token == 14 + j and SPACE.literal(token) == Conjunction(names)
    assert SPACE.index(Literal("red", negated=True)) == 7 + PROPOSITIONS.index("red")
    with pytest.raises(ValueError, match="no assignment this world"):
        SPACE.index(Conjunction(("red", "yellow")))
    assert not SPACE.knows(Conjunction(("red", "yellow"))) and SPACE.knows(Literal("red"))


def test_an_assignment_is_reached_where_all_of_it_holds_whatever_else_does():
    bg = SPACE.index(subgoal_of(["green", "blue"]))
    labels = [
        mask_of(s, PROPOSITIONS)
        for s in (["blue"], ["green"], ["blue", "green"], ["aqua", "blue", "green"], [])
    ]
    assert SPACE.reached(np.full(5, bg), np.array(labels)).tolist() == [
        False, False, True, True, False,
    ]  # fmt: skip
    blue = SPACE.index(Literal("blue"))
    not_blue = SPACE.index(Literal("blue", negated=True))
    got = SPACE.reached(np.array([blue, not_blue, not_blue]), np.array(labels[2:5]))
    # "!blue" is reached where some colour other than blue holds, blue or not
    assert got.tolist() == [True, True, False]
    assert not SPACE.reached(np.array([SPACE.pad]), np.array([0]))[0]


def test_the_training_draw_covers_letters_negations_and_assignments():
    seqs = SPACE.sample(np.random.default_rng(0), 20_000, 3, 4, 0.2)
    tokens = seqs[:, :3].ravel()
    counts = np.bincount(tokens, minlength=SPACE.n)
    assert (counts > 0).all()  # every token is drawn
    positive = counts[:7].sum() + counts[14:].sum()
    assert abs(counts[7:14].sum() / tokens.size - 0.2) < 0.01
    # a positive subgoal is uniform over the 7 letters and 5 assignments
    share = np.concatenate([counts[:7], counts[14:]]) / positive
    assert np.abs(share - 1 / 12).max() < 0.01
    assert (seqs[:, 1:3] != seqs[:, 0:2]).all()  # no subgoal right after itself
    assert (seqs[:, 3] == SPACE.pad).all()


def test_a_world_of_one_proposition_per_step_keeps_its_draw():
    plain = SubgoalSpace(list("abcd"))
    assert plain.m == 0 and plain.n == 8
    seqs = plain.sample(np.random.default_rng(1), 1000, 3, 3, 0.2)
    assert seqs.max() < 8 and (seqs[:, 1:] != seqs[:, :-1]).all()


def test_hindsight_relabels_with_assignments_the_episode_did_meet():
    labels = np.array(
        [mask_of(s, PROPOSITIONS) for s in ([], ["red"], ["magenta", "red"], [], ["blue"], [],
                                             ["blue", "green"], [])]
    )  # fmt: skip
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(300):
        seq = hindsight_sequence(SPACE, labels, 3, 4, 0.2, rng)
        length = int((seq != SPACE.pad).sum())
        j, beta, n = walk(SPACE, labels, seq)
        assert beta.sum() == length and j[-1] == length - 1  # every subgoal is met, in order
        seen |= {str(SPACE.literal(g)) for g in seq[:length]}
    assert {"magenta & red", "blue & green"} <= seen
    assert "aqua & blue" not in seen  # never held


def test_an_agent_file_keeps_its_assignments(tmp_path):
    import torch

    from fdo.agents import load_agent
    from fdo.agents.options.dqn.agent import DQNAgent
    from fdo.agents.presets import preset

    config = preset("flatworld", hidden=(16, 16), gcn_steps=1)
    agent = DQNAgent(config, (2,), 9, PROPOSITIONS, assignments=SPACE.assignments)
    assert agent.space.n == SPACE.n and agent.assignments == SPACE.assignments
    torch.save(agent.export(), tmp_path / "agent.pt")
    again = load_agent(tmp_path / "agent.pt")
    assert again.assignments == SPACE.assignments
    seq = np.array([[SPACE.index(Conjunction(("magenta", "red"))), SPACE.pad]])
    obs = np.zeros((1, 2), dtype=np.float32)
    assert torch.allclose(agent.q_values(obs, seq), again.q_values(obs, seq))
