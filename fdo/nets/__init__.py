"""Networks of the agent (paper A.9, Figure 12): perception, subgoal-sequence encoders, critics."""

from fdo.nets.critics import OptionCritic, SequenceValue
from fdo.nets.perception import CNN, perception_for
from fdo.nets.sequence import ChainGCN, SequenceGRU, make_sequence_encoder

__all__ = [
    "CNN",
    "ChainGCN",
    "OptionCritic",
    "SequenceGRU",
    "SequenceValue",
    "make_sequence_encoder",
    "perception_for",
]
