"""Test-time averaging over the 8 symmetries of the grid view."""

import numpy as np
import pytest
import torch

from fdo.envs.grid.core import MOVES, view_symmetries
from fdo.planner.symmetry import SymmetricCritic, turned


def test_the_eight_symmetries_map_moves_as_the_view_turns():
    syms = view_symmetries()
    assert len({(k, f) for k, f, _ in syms}) == 8
    n = 7
    for k, flip, perm in syms:
        assert sorted(perm) == [0, 1, 2, 3]
        for a, (dr, dc) in enumerate(MOVES):
            # a marker one step from the centre in direction a ends up in direction perm[a]
            view = torch.zeros(1, 1, n, n)
            view[0, 0, 3 + dr, 3 + dc] = 1
            r, c = np.argwhere(turned(view, k, flip)[0, 0].numpy())[0]
            assert (r - 3, c - 3) == tuple(MOVES[perm[a]])


class Pointer:
    """A critic that values the action pointing at the single marked cell (equivariant), plus
    a bias towards 'up' that no symmetry supports (an error the mean averages out)."""

    def __init__(self, bias=0.0):
        self.bias = bias
        self.v = None

    def q_values(self, obs, sequences, target=False):
        obs = torch.as_tensor(obs)
        n = obs.shape[-1] // 2
        out = torch.zeros(len(obs), 4)
        for i, view in enumerate(obs):
            r, c = np.argwhere(view[0].numpy())[0]
            for a, (dr, dc) in enumerate(MOVES):
                out[i, a] = -abs(r - n - dr) - abs(c - n - dc)
        out[:, 0] += self.bias
        return out

    def sequence_value(self, obs, sequences, target=False):
        return self.q_values(obs, sequences).max(1).values + self.bias


def views():
    obs = np.zeros((3, 1, 7, 7), dtype=np.uint8)
    obs[0, 0, 3, 5] = obs[1, 0, 0, 3] = obs[2, 0, 6, 1] = 1
    return obs


def test_an_equivariant_critic_is_unchanged_and_an_error_is_averaged():
    seqs = np.zeros((3, 2), dtype=np.int64)
    exact = Pointer()
    sym = SymmetricCritic(exact)
    np.testing.assert_allclose(sym.q_values(views(), seqs), exact.q_values(views(), seqs))
    np.testing.assert_allclose(
        sym.sequence_value(views(), seqs), exact.sequence_value(views(), seqs)
    )
    biased = SymmetricCritic(Pointer(bias=0.8))
    q = biased.q_values(views(), seqs).numpy()
    # each action gets the 'up' bias in 2 of the 8 views: 0.2 on every action, ranking unchanged
    np.testing.assert_allclose(q, exact.q_values(views(), seqs).numpy() + 0.2, rtol=1e-6)
    assert biased.v is None  # everything else is the agent's


def test_non_square_views_are_refused():
    with pytest.raises(ValueError, match="square"):
        SymmetricCritic(Pointer()).q_values(np.zeros((1, 1, 5, 7)), np.zeros((1, 2)))
