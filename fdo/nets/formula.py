"""Encoders of a whole task formula, for the formula-conditioned baselines of A.4 / A.9.

* :class:`RGCNFormulaEncoder` (GCN-LTL, after Vaezipoor et al. 2021, "LTL2Action"): a relational
  GCN over the formula's syntax tree, one edge type per operand role, T = 8 rounds with shared
  weights, 32-d nodes, read out at the root.
* :class:`GRUFormulaEncoder` (GRU-LTL, after Kuo et al. 2020): the formula's text as a token
  sequence through a 2-layer bidirectional GRU, 32-d.

Both take a list of :class:`fdo.logic.Formula` and return one 32-d row per formula. A formula's
graph or token ids are computed once (``lru_cache``; formulas are hashable and progression makes
the same ones recur all the time) and every batch encodes each distinct formula once.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import torch
from torch import nn

from fdo.logic import Choice, Constant, Formula, Literal, Reach, Until
from fdo.logic import Sequence as Steps

# ---------------------------------------------------------------------- the syntax-tree graph
OPERATORS = ("SEQ", "CHOICE", "UNTIL", "REACH", "ANYOF", "NOT", "TRUE", "FALSE")
"""Node types of the operators; each proposition name is one more node type after these."""

RELATIONS = (
    "seq-first",
    "seq-rest",
    "choice-option",
    "until-hold",
    "until-goal",
    "reach-goal",
    "anyof-option",
    "not-operand",
)
"""Edge types, one per operand role. Edges run from an operand to its operator, so messages
flow towards the root, where the graph is read out (as in LTL2Action)."""

_REL = {name: r for r, name in enumerate(RELATIONS)}
_OP = {name: t for t, name in enumerate(OPERATORS)}


@dataclass(frozen=True)
class FormulaGraph:
    """A formula's syntax tree: node 0 is the root; edge ``e`` carries ``src[e]`` (an operand)
    to ``dst[e]`` (its operator) under relation ``rel[e]``."""

    types: np.ndarray  # (n,) node types: index into OPERATORS, then len(OPERATORS) + proposition
    src: np.ndarray  # (E,)
    dst: np.ndarray  # (E,)
    rel: np.ndarray  # (E,)

    @property
    def n_nodes(self) -> int:
        return len(self.types)


@lru_cache(maxsize=1 << 17)
def formula_graph(formula: Formula, propositions: tuple[str, ...]) -> FormulaGraph:
    """The syntax tree of ``formula``. A sequence ``s1 ; s2 ; s3`` is read as ``s1 ; (s2 ; s3)``
    (edges seq-first / seq-rest), so any length uses two relations and order stays visible."""
    index = {p: i for i, p in enumerate(propositions)}
    types: list[int] = []
    edges: list[tuple[int, int, int]] = []  # (src, dst, rel)

    def node(kind: int) -> int:
        types.append(kind)
        return len(types) - 1

    def link(child: int, parent: int, role: str) -> None:
        edges.append((child, parent, _REL[role]))

    def literal(lit: Literal) -> int:
        if lit.name not in index:
            raise ValueError(
                f"proposition {lit.name!r} is not in this world (it has {', '.join(propositions)})"
            )
        if not lit.negated:
            return node(len(OPERATORS) + index[lit.name])
        root = node(_OP["NOT"])
        link(node(len(OPERATORS) + index[lit.name]), root, "not-operand")
        return root

    def literal_like(goal) -> int:
        if isinstance(goal, Literal):
            return literal(goal)
        root = node(_OP["ANYOF"])
        for option in goal.options:
            link(literal(option), root, "anyof-option")
        return root

    def build(f: Formula) -> int:
        if isinstance(f, Constant):
            return node(_OP["TRUE" if f.value else "FALSE"])
        if isinstance(f, Reach):
            root = node(_OP["REACH"])
            link(literal_like(f.goal), root, "reach-goal")
            return root
        if isinstance(f, Until):
            root = node(_OP["UNTIL"])
            link(literal_like(f.hold), root, "until-hold")
            link(literal_like(f.goal), root, "until-goal")
            return root
        if isinstance(f, Steps):
            return sequence(f.steps)
        if isinstance(f, Choice):
            root = node(_OP["CHOICE"])
            for option in f.options:
                link(build(option), root, "choice-option")
            return root
        raise TypeError(f"not a formula: {f!r}")

    def sequence(steps: tuple[Formula, ...]) -> int:
        if len(steps) == 1:
            return build(steps[0])
        root = node(_OP["SEQ"])
        link(build(steps[0]), root, "seq-first")
        link(sequence(steps[1:]), root, "seq-rest")
        return root

    build(formula)
    e = np.array(edges, dtype=np.int64).reshape(-1, 3)
    return FormulaGraph(np.array(types, dtype=np.int64), e[:, 0], e[:, 1], e[:, 2])


def _unique(formulas: Sequence[Formula], device=None) -> tuple[list[Formula], torch.Tensor]:
    """The distinct formulas of a batch and, per row, which of them it is (on ``device``)."""
    slot: dict[Formula, int] = {}
    rows = [slot.setdefault(f, len(slot)) for f in formulas]
    return list(slot), torch.tensor(rows, dtype=torch.long, device=device)


class RGCNFormulaEncoder(nn.Module):
    """Relational GCN over formula syntax trees (GCN-LTL, A.4), as LTL2Action's RGCNRootShared:

    ``h_0 = embed(type)``; ``T`` rounds of one shared relational convolution over
    ``[h, h_0]`` (the initial features are fed to every round):
    ``h_i <- tanh(W_self [h_i, h_0i] + sum_r sum_{j ->_r i} W_r [h_j, h_0j] + b)``;
    the output is a linear read-out of the root node.

    A batch is one flat node list (the graphs side by side, no padding) and one edge list sorted
    by relation. ``W [h_j, h_0j]`` splits into ``W^h h_j + W^0 h_0j``; the second term does not
    change between rounds and is computed once. A round is then one gather of the operands'
    ``h``, one matmul per relation over its contiguous block of edges, and a single
    ``index_add`` of all messages into their operators, not a gather and an ``index_add`` per
    relation (whose backward zero-fills a node-sized gradient per relation and round) nor dense
    per-relation block adjacencies padded to the largest graph (trees are very sparse and their
    sizes vary 5-70 nodes, so most of a dense block is padding and zeros); the timings:
    docs/decisions.md, "What limits the formula baselines' speed?".
    Graphs share no nodes, so a formula's embedding does not depend on the rest of its batch.
    """

    def __init__(self, propositions: Sequence[str], dim: int = 32, steps: int = 8):
        super().__init__()
        self.propositions = tuple(propositions)
        self.dim = dim
        self.steps = steps
        self.embed = nn.Embedding(len(OPERATORS) + len(self.propositions), dim)
        # weight[:, r]: relation r; weight[:, R]: the self loop
        self.weight = nn.Parameter(
            torch.randn(2 * dim, len(RELATIONS) + 1, dim) / math.sqrt(2 * dim)
        )
        self.bias = nn.Parameter(torch.zeros(dim))
        self.readout = nn.Linear(dim, dim)
        self.out_dim = dim

    def batch(self, formulas: Sequence[Formula]):
        """Node types, root positions, and the edges sorted by relation: operand and operator
        positions (on the encoder's device), and per relation present its id and number of
        edges."""
        graphs = [formula_graph(f, self.propositions) for f in formulas]
        sizes = np.array([g.n_nodes for g in graphs])
        roots = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        types = np.concatenate([g.types for g in graphs])
        src = np.concatenate([g.src + o for g, o in zip(graphs, roots)])
        dst = np.concatenate([g.dst + o for g, o in zip(graphs, roots)])
        rel = np.concatenate([g.rel for g in graphs])
        order = np.argsort(rel, kind="stable")
        rels, counts = np.unique(rel, return_counts=True)
        blocks = list(zip(rels.tolist(), counts.tolist()))
        device = self.embed.weight.device
        src, dst = torch.from_numpy(src[order]).to(device), torch.from_numpy(dst[order]).to(device)
        types, roots = torch.from_numpy(types).to(device), torch.from_numpy(roots).to(device)
        return types, roots, src, dst, blocks

    def encode(self, types, roots, src, dst, blocks) -> torch.Tensor:
        d, w = self.dim, self.weight
        self_loop = len(RELATIONS)
        counts = [n for _, n in blocks]

        def messages(x: torch.Tensor, half: slice) -> torch.Tensor:
            parts = x[src].split(counts)
            return torch.cat([p @ w[half, r] for (r, _), p in zip(blocks, parts)])

        h0 = self.embed(types)
        fixed_self = h0 @ w[d:, self_loop] + self.bias  # W^0 h_0 terms: the same every round
        fixed_msg = messages(h0, slice(d, None)) if blocks else None
        h = h0
        for _ in range(self.steps):
            m = h @ w[:d, self_loop] + fixed_self
            if blocks:
                m = m.index_add(0, dst, messages(h, slice(None, d)) + fixed_msg)
            h = torch.tanh(m)
        return self.readout(h[roots])

    def forward(self, formulas: Sequence[Formula]) -> torch.Tensor:
        distinct, rows = _unique(formulas, self.embed.weight.device)
        return self.encode(*self.batch(distinct))[rows]


# ---------------------------------------------------------------------- the token sequence
_TOKEN = re.compile(r"\s*([a-z_][a-z0-9_]*|[()!;|U])")
SYMBOLS = ("(", ")", ";", "|", "!", "U", "true", "false")
"""The tokens of the text form besides proposition names."""


@lru_cache(maxsize=1 << 17)
def _tokens(formula: Formula) -> tuple[str, ...]:
    text = str(formula)
    tokens, pos = [], 0
    while pos < len(text):
        match = _TOKEN.match(text, pos)
        if match is None:  # the printer writes only what the parser reads
            raise ValueError(f"cannot tokenise {text!r} at position {pos}")
        tokens.append(match.group(1))
        pos = match.end()
    return tuple(tokens)


def tokenize(formula: Formula) -> list[str]:
    """The printed formula as tokens: ``(!a U b) ; c`` -> ``( ! a U b ) ; c``."""
    return list(_tokens(formula))


def detokenize(tokens: Sequence[str]) -> str:
    """Text that :func:`fdo.logic.parse` reads back: ``parse(detokenize(tokenize(f))) == f``."""
    out: list[str] = []
    for i, tok in enumerate(tokens):
        glue = i == 0 or tok == ")" or tokens[i - 1] in ("(", "!")
        out.append(tok if glue else " " + tok)
    return "".join(out)


@lru_cache(maxsize=1 << 17)
def token_ids(formula: Formula, propositions: tuple[str, ...]) -> np.ndarray:
    """Token indices: SYMBOLS first, then the propositions in world order."""
    vocab = {tok: i for i, tok in enumerate(SYMBOLS + propositions)}
    try:
        return np.array([vocab[t] for t in _tokens(formula)], dtype=np.int64)
    except KeyError as err:
        raise ValueError(
            f"proposition {err.args[0]!r} is not in this world (it has {', '.join(propositions)})"
        ) from None


class GRUFormulaEncoder(nn.Module):
    """The formula's tokens, embedded (32-d), through a 2-layer bidirectional GRU (GRU-LTL, A.4
    and A.9); the last hidden states of both directions are projected to 32-d."""

    def __init__(self, propositions: Sequence[str], dim: int = 32, layers: int = 2):
        super().__init__()
        self.propositions = tuple(propositions)
        n_tokens = len(SYMBOLS) + len(self.propositions)
        self.pad = n_tokens
        self.embed = nn.Embedding(n_tokens + 1, dim, padding_idx=n_tokens)
        self.gru = nn.GRU(dim, dim, num_layers=layers, batch_first=True, bidirectional=True)
        self.proj = nn.Linear(2 * dim, dim)
        self.out_dim = dim

    def batch(self, formulas: Sequence[Formula]) -> tuple[torch.Tensor, torch.Tensor]:
        """Padded token ids (G, L), on the encoder's device, and lengths (G,), on the CPU (where
        ``pack_padded_sequence`` reads them)."""
        ids = [token_ids(f, self.propositions) for f in formulas]
        lengths = np.array([len(x) for x in ids], dtype=np.int64)
        out = np.full((len(ids), lengths.max()), self.pad, dtype=np.int64)
        for b, x in enumerate(ids):
            out[b, : len(x)] = x
        return torch.from_numpy(out).to(self.embed.weight.device), torch.from_numpy(lengths)

    def encode(self, ids: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        packed = nn.utils.rnn.pack_padded_sequence(
            self.embed(ids), lengths, batch_first=True, enforce_sorted=False
        )
        _, h = self.gru(packed)  # (layers*2, G, dim)
        return self.proj(torch.cat([h[-2], h[-1]], dim=1))

    def forward(self, formulas: Sequence[Formula]) -> torch.Tensor:
        distinct, rows = _unique(formulas, self.embed.weight.device)
        return self.encode(*self.batch(distinct))[rows]


def make_formula_encoder(
    kind: str, propositions: Sequence[str], dim: int = 32, steps: int = 8
) -> nn.Module:
    """``"gcn"``: the R-GCN of GCN-LTL; ``"gru"``: the GRU of GRU-LTL."""
    if kind == "gcn":
        return RGCNFormulaEncoder(propositions, dim, steps)
    if kind == "gru":
        return GRUFormulaEncoder(propositions, dim)
    raise ValueError(f"unknown formula encoder {kind!r}: use 'gcn' or 'gru'")


__all__ = [
    "OPERATORS",
    "RELATIONS",
    "SYMBOLS",
    "FormulaGraph",
    "GRUFormulaEncoder",
    "RGCNFormulaEncoder",
    "detokenize",
    "formula_graph",
    "make_formula_encoder",
    "token_ids",
    "tokenize",
]
