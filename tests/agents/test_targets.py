"""Eq. 2 and eq. 4 against hand-computed values on a short trajectory."""

import numpy as np
import pytest
import torch

from fdo.agents.options.rows import episode_rows
from fdo.agents.options.subgoals import SubgoalSpace
from fdo.agents.options.targets import q_target, v_target
from fdo.envs.labels import masks_of_indices

SPACE = SubgoalSpace(("a", "b", "c"))
A, B, C = 0, 1, 2
PAD = SPACE.pad
G, COST, RF = 0.9, 0.1, 1.0


def rows_for(labels, seq):
    seq = np.array(seq + [PAD] * (4 - len(seq)))
    masks = masks_of_indices(labels)  # the letters' indices (-1: none) as label masks
    return episode_rows(SPACE, masks, np.zeros(len(labels), dtype=int), seq, G, COST, RF)


def test_trajectory_rows_by_hand():
    # xi = [a, b]: a is entered at step 1 (s_2), b at step 3 (s_4), which ends the episode.
    r = rows_for([-1, A, C, B, A], [A, B])
    assert r.success and len(r.actions) == 4  # the step after success is cut off
    np.testing.assert_allclose(r.rewards, [-0.1, -0.1, -0.1, 0.9])
    np.testing.assert_array_equal(r.beta, [0, 1, 0, 1])
    np.testing.assert_array_equal(r.sequences[:, 0], [A, A, B, B])
    np.testing.assert_array_equal(r.sequences[:, 1], [B, B, PAD, PAD])
    np.testing.assert_array_equal(r.boot_offset, [2, 1, 2, 1])
    # V_MC(t, t'): rewards until the current subgoal is reached
    np.testing.assert_allclose(r.mc_sub, [-0.1 - 0.09, -0.1, -0.1 + 0.9 * 0.9, 0.9], rtol=1e-6)
    # V_MC(t, T): rewards to the end
    mc_end3 = 0.9
    mc_end2 = -0.1 + G * mc_end3
    mc_end1 = -0.1 + G * mc_end2
    mc_end0 = -0.1 + G * mc_end1
    np.testing.assert_allclose(r.mc_end, [mc_end0, mc_end1, mc_end2, mc_end3], rtol=1e-6)


def test_failed_trajectory_has_no_bootstrap_for_the_unreached_subgoal():
    r = rows_for([-1, A, C], [A, B])
    assert not r.success
    np.testing.assert_array_equal(r.has_boot, [True, True, False])
    np.testing.assert_allclose(r.rewards, [-0.1] * 3)


def test_negated_subgoal_is_reached_by_any_other_letter():
    r = rows_for([-1, A, C], [SPACE.k + A])  # !a
    assert r.success and len(r.actions) == 3
    np.testing.assert_array_equal(r.beta, [0, 0, 1])


def test_eq4_q_target():
    rewards = torch.tensor([-0.1, 0.9, -0.1])
    beta = torch.tensor([0.0, 1.0, 1.0])
    next_v = torch.tensor([5.0, 0.0, 0.5])  # V(s'; future); 0 when future is empty
    next_q = torch.tensor([0.3, 7.0, 7.0])  # ignored where beta = 1
    out = q_target(rewards, beta, next_v, next_q, G)
    np.testing.assert_allclose(out.numpy(), [-0.1 + G * 0.3, 0.9, -0.1 + G * 0.5], rtol=1e-6)


def test_eq2_v_target_takes_the_max_of_td_and_monte_carlo():
    mc_sub = torch.tensor([-0.19, -0.19, -0.3])
    steps = torch.tensor([2, 2, 0])
    boot = torch.tensor([0.5, -1.0, 0.0])
    has_boot = torch.tensor([True, True, False])
    own = torch.tensor([0.0, 0.0, 0.2])
    mc_end = torch.tensor([0.1, 0.1, -0.3])
    out = v_target(mc_sub, steps, boot, has_boot, own, mc_end, G)
    td0 = -0.19 + G**2 * 0.5  # 0.215 > mc_end 0.1
    np.testing.assert_allclose(out.numpy(), [td0, 0.1, 0.2], rtol=1e-6)


@pytest.mark.parametrize("gamma", [0.5, 0.99])
def test_targets_agree_with_discounted_return_when_values_are_exact(gamma):
    # On a successful single-subgoal episode, V's TD target with V(s_T; empty) = 0 is the return.
    seq = np.array([B, PAD, PAD, PAD])
    labels = masks_of_indices([-1, -1, B])
    r = episode_rows(SPACE, labels, np.zeros(3, dtype=int), seq, gamma, COST, RF)
    out = v_target(
        torch.tensor(r.mc_sub),
        torch.tensor(r.boot_offset),
        torch.zeros(3),
        torch.tensor(r.has_boot),
        torch.zeros(3),
        torch.tensor(r.mc_end),
        gamma,
    )
    expected = [
        -COST - gamma * COST + gamma**2 * (RF - COST),
        -COST + gamma * (RF - COST),
        RF - COST,
    ]
    np.testing.assert_allclose(out.numpy(), expected, rtol=1e-5)
