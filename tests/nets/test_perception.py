"""The CNN perception module: shapes, bad input, and the bfloat16 path against float32."""

import pytest
import torch

from fdo.nets import CNN


def test_cnn_output_size_and_too_small_input():
    assert CNN((5, 7, 7)).out_dim == 64  # 7 -> 6 -> 4 -> 1
    with pytest.raises(ValueError, match="too small"):
        CNN((5, 5, 5))


def test_bf16_cnn_matches_float32_and_trains():
    torch.manual_seed(0)
    full, half = CNN((13, 17, 17)), CNN((13, 17, 17), bf16=True)
    half.load_state_dict(full.state_dict())  # same parameters, same state-dict keys
    x = torch.randint(0, 2, (8, 13, 17, 17), dtype=torch.uint8)
    a, b = full(x), half(x)
    assert b.dtype == torch.float32 and b.shape == a.shape
    assert (a - b).abs().max() <= 0.02 * a.abs().max() + 1e-3
    b.sum().backward()
    grads = [p.grad for p in half.parameters()]
    assert all(g is not None and g.dtype == torch.float32 and g.abs().sum() > 0 for g in grads)


def test_last_layer_as_linear_equals_the_convolution():
    """On a 7x7 view the last kernel covers its whole input; that layer runs as a Linear over
    the same weights, and must give the convolution's features and gradients."""
    torch.manual_seed(0)
    net = CNN((10, 7, 7))
    assert net.last_is_linear and not CNN((10, 9, 9)).last_is_linear
    x = (torch.rand(32, 10, 7, 7) < 0.3).float()
    fast = net(x)
    (g_fast,) = torch.autograd.grad(fast.square().sum(), net.convs[-1].weight)
    net.last_is_linear = False
    slow = net(x)
    (g_slow,) = torch.autograd.grad(slow.square().sum(), net.convs[-1].weight)
    assert fast.shape == slow.shape == (32, 64)
    assert torch.allclose(fast, slow, atol=1e-5)
    assert torch.allclose(g_fast, g_slow, atol=1e-4)
