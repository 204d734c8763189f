"""The vectorised training-sequence sampler against the logic layer's reference sampler."""

import numpy as np

from fdo.agents.options.subgoals import SubgoalSpace
from fdo.logic import sample_sequence

PROPS = ("a", "b", "c", "d", "e")


def test_vectorised_sampler_keeps_the_reference_constraints():
    space = SubgoalSpace(PROPS)
    seqs = space.sample(np.random.default_rng(0), 4000, 4, 6, p_negated=0.2)
    assert seqs.shape == (4000, 6)
    assert (seqs[:, 4:] == space.pad).all() and (seqs[:, :4] < space.n).all()
    assert not (seqs[:, 1:4] == seqs[:, :3]).any()  # no literal repeats the one before it
    negated = (seqs[:, :4] >= space.k).mean()
    assert abs(negated - 0.2) < 0.02


def test_vectorised_sampler_matches_the_reference_distribution():
    space, rng = SubgoalSpace(PROPS), np.random.default_rng(1)
    fast = space.sample(rng, 20000, 2, 2, p_negated=0.2)
    ref = np.array(
        [[space.index(lit) for lit in sample_sequence(rng, PROPS, 2, 0.2)] for _ in range(20000)]
    )
    for col in range(2):  # marginals of both positions agree within sampling noise
        f = np.bincount(fast[:, col], minlength=space.n) / len(fast)
        r = np.bincount(ref[:, col], minlength=space.n) / len(ref)
        assert np.abs(f - r).max() < 0.015
    pairs = lambda s: np.bincount(s[:, 0] * space.n + s[:, 1], minlength=space.n**2) / len(s)  # noqa: E731
    assert np.abs(pairs(fast) - pairs(ref)).max() < 0.01
