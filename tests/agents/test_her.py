"""Hindsight relabelling (A.10) on known trajectories."""

import numpy as np

from fdo.agents.options.rows import episode_rows, hindsight_sequence, walk
from fdo.agents.options.subgoals import SubgoalSpace
from fdo.envs.labels import masks_of_indices

SPACE = SubgoalSpace(("a", "b", "c"))
PAD = SPACE.pad


def test_relabelled_sequence_is_satisfied_and_switches_at_first_reach():
    labels = masks_of_indices([-1, 2, -1, 0, 2, -1, 1])  # c, a, c, b (label masks)
    for seed in range(200):
        rng = np.random.default_rng(seed)
        seq = hindsight_sequence(SPACE, labels, max_length=3, width=5, p_negated=0.3, rng=rng)
        assert seq is not None and seq.shape == (5,)
        length = int((seq != PAD).sum())
        assert 1 <= length <= 3
        j, beta, n = walk(SPACE, labels, seq)
        assert beta.sum() == length, "every relabelled subgoal is reached in order"
        rows = episode_rows(SPACE, labels, np.zeros(len(labels), dtype=int), seq, 0.99, 0.01, 1.0)
        assert rows.success
        assert rows.rewards[-1] > 0.9 and (rows.rewards[:-1] < 0).all(), (
            "R_F when xi'[-1] is reached"
        )


def test_relabelling_a_known_trajectory():
    labels = masks_of_indices([-1, 2, -1, 0])  # the agent entered c then a
    seen = set()
    for seed in range(300):
        seq = hindsight_sequence(SPACE, labels, 2, 2, 0.0, np.random.default_rng(seed))
        seen.add(tuple(int(x) for x in seq))
    # without negations the satisfied sequences of length <= 2 are: c, a, c->a
    assert seen == {(2, PAD), (0, PAD), (2, 0)}


def test_no_event_means_nothing_to_relabel():
    assert hindsight_sequence(SPACE, np.array([0, 0]), 3, 3, 0.2, np.random.default_rng(0)) is None
