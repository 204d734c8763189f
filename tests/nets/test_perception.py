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
