"""The sequence encoders of xi: the chain GCN (paper) and the bidirectional GRU (ablation)."""

import pytest
import torch

from fdo.agents import DQNAgent, preset
from fdo.evaluate import evaluate
from fdo.nets.sequence import make_sequence_encoder

N = 10  # subgoals; index 10 pads


@pytest.mark.parametrize("kind", ["gcn", "gru"])
def test_empty_futures_embed_to_zero_and_padding_is_ignored(kind):
    enc = make_sequence_encoder(kind, N, dim=8, steps=2)
    assert torch.equal(enc(torch.zeros(3, 0, dtype=torch.long)), torch.zeros(3, 8))
    assert torch.equal(enc(torch.full((2, 4), N)), torch.zeros(2, 8))
    seq = torch.tensor([[1, 2, N], [3, N, N]])
    wider = torch.cat([seq, torch.full((2, 3), N)], dim=1)
    torch.testing.assert_close(enc(seq), enc(wider))
    assert not torch.allclose(enc(seq)[0], enc(seq)[1])


def test_a_gru_encoder_agent_plans_around_unsafe_symbols():
    # The unsafe mask asks Q_q(s, a; empty) with a zero-width future (it crashed the GRU once).
    agent = DQNAgent(
        preset("letter", encoder="gru", buffer_size=1000), (5, 7, 7), 4, tuple("abcde")
    )
    records = evaluate(agent, "fdo/Letter-v0", "!a U b", episodes=2, seed=0)
    assert len(records) == 2


def _chain_gcn_by_the_formula(enc, seq):
    """h_i <- relu(W_self h_i + W_next h_{i+1} + W_prev h_{i-1} + b) on each chain, node by
    node, all rounds and all nodes; the read-out is node 0."""
    out = []
    for row in seq.tolist():
        nodes = [g for g in row if g != enc.pad]
        if not nodes:
            out.append(torch.zeros(enc.dim))
            continue
        h = [enc.embed.weight[g] for g in nodes]
        for k in range(enc.weight.shape[0]):
            w = enc.weight[k]
            new = []
            for i in range(len(h)):
                x = h[i] @ w[0] + enc.bias[k]
                if i + 1 < len(h):
                    x = x + h[i + 1] @ w[1]
                if i > 0:
                    x = x + h[i - 1] @ w[2]
                new.append(torch.relu(x))
            h = new
        out.append(h[0])
    return torch.stack(out)


@pytest.mark.parametrize("steps", [1, 3, 8])
def test_chain_gcn_is_the_r_gcn_of_its_docstring(steps):
    """The batched GCN (distinct rows encoded once, last rounds truncated) computes exactly
    the per-node formula, values and gradients, on a batch with repeats and empty rows."""
    torch.manual_seed(steps)
    enc = make_sequence_encoder("gcn", N, dim=8, steps=steps)
    rows = torch.randint(0, N, (12, 5))
    lengths = torch.tensor([5, 4, 3, 2, 1, 0, 5, 3, 0, 1, 2, 4])
    rows[torch.arange(5)[None] >= lengths[:, None]] = N
    seq = torch.cat([rows, rows[:6]])  # repeats
    fast, slow = enc(seq), _chain_gcn_by_the_formula(enc, seq)
    torch.testing.assert_close(fast, slow, atol=1e-5, rtol=1e-5)
    grads = [torch.autograd.grad(f.square().sum(), enc.weight)[0] for f in (fast, slow)]
    torch.testing.assert_close(grads[0], grads[1], atol=1e-4, rtol=1e-4)


def test_chain_gcn_with_too_many_subgoals_for_one_int64_key():
    big = 5000  # 6 columns of base 5001 do not fit 62 bits: rows are deduplicated as rows
    enc = make_sequence_encoder("gcn", big, dim=4, steps=2)
    seq = torch.tensor(
        [[1, 4999, 7, 3, 2, 9], [1, 4999, 7, 3, 2, 9], [big] * 6, [5, big, big, big, big, big]]
    )
    torch.testing.assert_close(enc(seq), _chain_gcn_by_the_formula(enc, seq), atol=1e-5, rtol=1e-5)
