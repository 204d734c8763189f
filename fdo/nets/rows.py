"""Row-invariant inference: every row of a batch computed as it would be alone.

A float matrix product over a batch of ``M`` rows is free to sum each row's products in an order
that depends on ``M`` (BLAS picks its kernel by shape: a matrix-vector product for one row, a
blocked GEMM for many), and an elementwise ``softplus`` or ``sigmoid`` runs the SIMD form on the
rows that fill a vector and the scalar form on the tail. The results differ in the last bit, and
a Navigation episode (a MuJoCo rollout steered by the actor and the shield for hundreds of steps)
amplifies a last-bit difference into another path (docs/methods/options-ppo.md,
"Executing tasks in a continuous world"). Under `row_invariant()` the nets of
`fdo.nets.continuous` and the chain GCN compute each row with shapes of its own:

* `RowLinear` (the continuous nets' linear layers) and `addmm_rows` multiply row by row (one
  ``bmm`` of 1-row products: the same product, whatever the batch);
* the chain GCN encodes the rows of each sequence length apart, so a row's rounds have its own
  size whatever the other rows' lengths;
* `padded` pads a call's rows to a multiple of `ROW_BLOCK`, so that every row of a (B, k) output
  falls in a full SIMD vector.

Training never enters it (1-row products are slower than one GEMM of the batch); the
planners do, so that an evaluated episode replays alone to the same result. It makes a batch of
one machine equal to a single episode of the same machine; another CPU (another SIMD width or
BLAS kernel) can still differ in the last bit.
"""

from __future__ import annotations

import contextlib
import threading

import numpy as np
import torch
from torch import nn

ROW_BLOCK = 16
"""Rows are padded to a multiple of this (16 float32 rows of 2 columns fill the 2 x 16 lanes
that an AVX-512 loop takes per step; fewer lanes divide it)."""

_state = threading.local()


def invariant() -> bool:
    """Whether this thread is inside `row_invariant()`."""
    return getattr(_state, "on", False)


@contextlib.contextmanager
def row_invariant():
    """Within it, the nets compute each row as they would alone (see the module)."""
    before = invariant()
    _state.on = True
    try:
        yield
    finally:
        _state.on = before


def matmul_rows(x: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    """``x (B, K) @ w (K, N)``, each row as a product of its own."""
    if x.shape[0] == 0:
        return x.new_zeros((0, w.shape[1]))
    return torch.bmm(x.unsqueeze(1), w.unsqueeze(0).expand(x.shape[0], -1, -1)).squeeze(1)


def addmm_rows(bias: torch.Tensor, x: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    """``bias + x @ w``: ``torch.addmm``, row by row under `row_invariant()`."""
    if invariant():
        return matmul_rows(x, w) + bias
    return torch.addmm(bias, x, w)


class RowLinear(nn.Linear):
    """``nn.Linear`` (the same parameters and state-dict keys) whose rows are computed apart
    under `row_invariant()`."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not invariant() or x.dim() != 2:
            return super().forward(x)
        y = matmul_rows(x, self.weight.t())
        return y if self.bias is None else y + self.bias


def padded(fn, *args):
    """``fn(*args)`` with every array argument's rows padded (repeating its last row) to a
    multiple of `ROW_BLOCK`, and the outputs cut back to the rows given; within
    `row_invariant()`. Arguments are NumPy arrays or tensors with rows on axis 0, all with the
    same number of rows; outputs are a tensor or a tuple of them."""
    n = len(args[0])
    extra = -n % ROW_BLOCK

    def pad(a):
        if extra == 0 or n == 0:
            return a
        if isinstance(a, torch.Tensor):
            return torch.cat([a, a[-1:].expand(extra, *a.shape[1:])])
        a = np.asarray(a)
        return np.concatenate([a, np.repeat(a[-1:], extra, axis=0)])

    with row_invariant():
        out = fn(*(pad(a) for a in args))
    if isinstance(out, tuple):
        return tuple(o[:n] for o in out)
    return out[:n]


__all__ = ["ROW_BLOCK", "RowLinear", "addmm_rows", "invariant", "matmul_rows", "padded",
           "row_invariant"]  # fmt: skip
