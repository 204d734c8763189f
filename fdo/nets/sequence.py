"""Encoders of a future subgoal sequence xi (paper A.5, A.9).

A sequence is a LongTensor (B, L) of subgoal indices, padded with ``pad`` (= |G|) on the right;
an empty sequence (all padding) encodes to the zero vector.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from fdo.nets.rows import addmm_rows, invariant


class ChainGCN(nn.Module):
    """Relational GCN over the chain graph g_1 -> g_2 -> ... -> g_L (A.5: directed successor edges).

    Each of the ``steps`` rounds (8 in the paper) updates node i from itself, its successor i+1 and
    its predecessor i-1 through three separate weights (a self loop plus two edge types, as in an
    R-GCN), so the order of the subgoals is visible:
    ``h_i <- relu(W_self h_i + W_next h_{i+1} + W_prev h_{i-1} + b)``.
    On a chain of length L that is one (L*dim x L*dim) block-tridiagonal matrix per round, built
    once per forward pass; a round is then a single addmm (the cost is per-op overhead, so fewer
    ops per round is what counts).
    The read-out is the first node: the subgoal to reach next, in the context of the ones after it.
    Two exact savings: each distinct sequence of a batch is encoded once, and the last rounds
    compute only the nodes whose messages can still reach node 0. What each saves:
    docs/agent.md, "Networks".
    """

    def __init__(self, n_subgoals: int, dim: int = 32, steps: int = 8):
        super().__init__()
        self.pad = n_subgoals
        self.dim = dim
        self.embed = nn.Embedding(n_subgoals + 1, dim, padding_idx=n_subgoals)
        # weight[k, r]: round k, relation r in (self, from successor, from predecessor)
        self.weight = nn.Parameter(torch.randn(steps, 3, dim, dim) / math.sqrt(3 * dim))
        self.bias = nn.Parameter(torch.zeros(steps, dim))
        self.out_dim = dim

    def forward(self, seq: torch.Tensor) -> torch.Tensor:
        n, d = seq.shape[0], self.dim
        lengths = (seq != self.pad).sum(1)
        length = int(lengths.max()) if seq.numel() else 0
        out = torch.zeros(n, d, device=seq.device)
        if length == 0:
            return out
        seq = seq[:, :length]  # padding is on the right; the columns past it carry nothing
        # Each distinct non-empty sequence is encoded once (a replay batch repeats many)
        distinct, slot = self._distinct(seq, lengths > 0)
        if invariant():  # each length apart: a row's rounds have its own size (fdo.nets.rows)
            own = (distinct != self.pad).sum(1)
            h = torch.zeros(len(distinct), d, device=seq.device)
            for size in own.unique().tolist():
                rows = own == size
                h[rows] = self._rounds(distinct[rows, :size], size)
        else:
            h = self._rounds(distinct, length)
        return torch.cat([out[:1], h])[slot]  # slot 0: the empty sequence, zeros

    def _distinct(self, seq: torch.Tensor, nonempty: torch.Tensor):
        """The distinct non-empty rows of ``seq``, and for every row its index into them plus
        one (0 for an empty row)."""
        n, length = seq.shape
        base = self.pad + 1
        if length * math.log2(base) < 62:  # each row as one int64 key: a 1-D unique is cheap
            key = (seq * base ** torch.arange(length, device=seq.device)).sum(1)
            _, inverse = torch.unique(key, return_inverse=True)
        else:
            _, inverse = torch.unique(seq, dim=0, return_inverse=True)
        first = torch.empty(int(inverse.max()) + 1, dtype=torch.long, device=seq.device)
        first.scatter_(0, inverse, torch.arange(n, device=seq.device))
        used = nonempty[first]  # the unique rows that are not the empty sequence
        slot = torch.where(used, torch.cumsum(used.long(), 0), 0)[inverse]
        return seq[first[used]], slot

    def _rounds(self, seq: torch.Tensor, length: int) -> torch.Tensor:
        n, d = seq.shape[0], self.dim
        eye = torch.eye(length, device=seq.device)
        # rel[1][i, j] = 1 iff i = j + 1 (j hears its successor), rel[2] the predecessor
        rel = torch.stack([eye, eye.roll(1, 0).tril(-1), eye.roll(-1, 0).triu(1)])
        big = torch.einsum("rij,krab->kiajb", rel, self.weight).reshape(-1, length * d, length * d)
        steps = big.shape[0]
        bias = self.bias.repeat(1, length)  # (steps, L*d)
        mask = (seq != self.pad).float().repeat_interleave(d, dim=1)  # (n, L*d)
        h = self.embed(seq).reshape(n, length * d)  # padding embeds to zero
        # unbind, not big[k]: each indexed view's backward would zero-fill a copy of all of big
        for k, (w, b) in enumerate(zip(big.unbind(0), bias.unbind(0))):
            # Only node 0 is read out, and a message moves one node per round: after round k,
            # nodes farther than steps-1-k from node 0 are never read again, so the round
            # computes only the nearer ones (the same values, less work).
            width = min(length, steps - k) * d
            h = torch.relu(addmm_rows(b[:width], h, w[: h.shape[1], :width])) * mask[:, :width]
        return h[:, :d]


class SequenceGRU(nn.Module):
    """2-layer bidirectional GRU over one-hot subgoals (A.5 ablation "GRU"); 32 hidden units."""

    def __init__(self, n_subgoals: int, dim: int = 32, layers: int = 2):
        super().__init__()
        self.pad = n_subgoals
        self.n = n_subgoals
        self.gru = nn.GRU(n_subgoals, dim, num_layers=layers, batch_first=True, bidirectional=True)
        self.proj = nn.Linear(2 * dim, dim)
        self.out_dim = dim

    def forward(self, seq: torch.Tensor) -> torch.Tensor:
        lengths = (seq != self.pad).sum(1)
        if seq.shape[1] == 0 or not bool(lengths.any()):  # nothing to read: as ChainGCN, zeros
            return torch.zeros(seq.shape[0], self.out_dim, device=seq.device)
        onehot = nn.functional.one_hot(seq.clamp(max=self.n - 1), self.n).float()
        onehot = onehot * (seq != self.pad).unsqueeze(-1)
        packed = nn.utils.rnn.pack_padded_sequence(
            onehot, lengths.clamp(min=1).cpu(), batch_first=True, enforce_sorted=False
        )
        _, h = self.gru(packed)  # (layers*2, B, dim)
        out = self.proj(torch.cat([h[-2], h[-1]], dim=1))
        return out * (lengths > 0).unsqueeze(-1).float()


def make_sequence_encoder(kind: str, n_subgoals: int, dim: int = 32, steps: int = 8) -> nn.Module:
    if kind == "gcn":
        return ChainGCN(n_subgoals, dim, steps)
    if kind == "gru":
        return SequenceGRU(n_subgoals, dim)
    raise ValueError(f"unknown sequence encoder {kind!r}: use 'gcn' or 'gru'")
