"""The squashed Gaussian of the PPO actor: the world's action of a sample, and the entropy the
bonus rewards (exact for the clip, an estimate of the squashed action's for tanh)."""

import math

import numpy as np
import pytest
import torch

from fdo.nets.continuous import action_entropy, gaussian_entropy, to_world


def squashed_entropy_by_quadrature(mean: float, std: float) -> float:
    """-int p(y) log p(y) dy of y = tanh(u), u ~ N(mean, std^2), on a fine grid of u."""
    u = np.linspace(mean - 12 * std, mean + 12 * std, 400_001)
    log_pu = -0.5 * ((u - mean) / std) ** 2 - math.log(std) - 0.5 * math.log(2 * math.pi)
    a = np.abs(u)  # log(1 - tanh(u)^2) = log(4) - 2|u| - 2 log(1 + exp(-2|u|)), no overflow
    log_py = log_pu - (math.log(4) - 2 * a - 2 * np.log1p(np.exp(-2 * a)))
    return float(-np.trapezoid(np.exp(log_pu) * log_py, u))


@pytest.mark.parametrize("mean, std", [(0.0, 0.5), (0.8, 1.0), (-1.5, 2.0)])
def test_the_tanh_entropy_estimate_matches_quadrature(mean, std):
    noise = torch.from_numpy(np.random.default_rng(0).standard_normal((200_000, 1))).float()
    m, s = torch.full((len(noise), 1), mean), torch.full((len(noise), 1), std)
    estimate = action_entropy(m, s, "tanh", noise).mean().item()
    assert estimate == pytest.approx(squashed_entropy_by_quadrature(mean, std), abs=0.01)


def test_the_tanh_entropy_is_bounded_and_the_clip_one_is_not():
    """The bonus cannot widen a squashed std without end: its entropy peaks near std 1 and
    falls after it, below the uniform's log 2; the Gaussian's grows with the std."""
    noise = torch.from_numpy(np.random.default_rng(1).standard_normal((100_000, 1))).float()
    stds = [0.3, 1.0, 3.0, 30.0]
    tanh = [
        action_entropy(torch.zeros(1, 1), torch.full((1, 1), s), "tanh", noise).mean() for s in stds
    ]
    clip = [action_entropy(torch.zeros(1, 1), torch.full((1, 1), s), "clip") for s in stds]
    assert max(tanh) < math.log(2)
    assert tanh[1] > tanh[0] and tanh[1] > tanh[2] > tanh[3]
    assert all(b > a for a, b in zip(clip, clip[1:]))
    torch.testing.assert_close(clip[2], gaussian_entropy(torch.full((1, 1), 3.0)))


def test_the_tanh_entropy_gradient_stops_widening_the_std():
    log_std = torch.tensor([2.0], requires_grad=True)  # std 7.4: far past the saturation
    noise = torch.from_numpy(np.random.default_rng(2).standard_normal((4096, 1))).float()
    h = action_entropy(torch.zeros(4096, 1), log_std.exp().expand(4096, 1), "tanh", noise)
    h.mean().backward()
    assert log_std.grad.item() < 0  # the bonus narrows it


def test_a_capped_entropy_stops_rewarding_a_std_past_the_cap():
    std = torch.tensor([[0.5, 4.0]], requires_grad=True)
    h = action_entropy(torch.zeros(1, 2), std, "clip", std_cap=1.0)
    torch.testing.assert_close(h, gaussian_entropy(torch.tensor([[0.5, 1.0]])))
    h.sum().backward()
    torch.testing.assert_close(std.grad, torch.tensor([[2.0, 0.0]]))  # d log(std) below only
    uncapped = action_entropy(torch.zeros(1, 2), torch.tensor([[0.5, 4.0]]), "clip")
    assert uncapped.item() > h.item()


def test_the_world_action_of_a_sample():
    u = np.array([[-3.0, 0.2], [0.5, 7.0]])
    np.testing.assert_allclose(to_world(u, "clip"), [[-1.0, 0.2], [0.5, 1.0]])
    np.testing.assert_allclose(to_world(u, "tanh"), np.tanh(u))
    torch.testing.assert_close(to_world(torch.tensor(u), "tanh"), torch.tanh(torch.tensor(u)))
    assert np.abs(to_world(u * 100, "tanh")).max() <= 1.0
