"""The sequence encoders of xi: the chain GCN (paper) and the bidirectional GRU (ablation)."""

import pytest
import torch

from fdo.agents import Agent, preset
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
    agent = Agent(preset("letter", encoder="gru", buffer_size=1000), (5, 7, 7), 4, tuple("abcde"))
    records = evaluate(agent, "fdo/Letter-v0", "!a U b", episodes=2, seed=0)
    assert len(records) == 2
