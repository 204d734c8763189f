"""Networks (paper A.9, Figure 12): perception, subgoal-sequence and formula encoders, critics;
the Gaussian actors and value nets of the continuous worlds (``continuous``)."""

from fdo.nets.continuous import GaussianActor, OptionValue, RunningNorm, VectorSequenceValue
from fdo.nets.critics import FormulaCritic, OptionCritic, SequenceValue
from fdo.nets.formula import GRUFormulaEncoder, RGCNFormulaEncoder, make_formula_encoder
from fdo.nets.perception import CNN, perception_for
from fdo.nets.sequence import ChainGCN, SequenceGRU, make_sequence_encoder

__all__ = [
    "CNN",
    "ChainGCN",
    "FormulaCritic",
    "GaussianActor",
    "GRUFormulaEncoder",
    "OptionCritic",
    "OptionValue",
    "RGCNFormulaEncoder",
    "RunningNorm",
    "SequenceGRU",
    "SequenceValue",
    "VectorSequenceValue",
    "make_formula_encoder",
    "make_sequence_encoder",
    "perception_for",
]
