"""The subgoal set G (paper A.9): every proposition and every negated proposition.

Index ``i < k`` is the literal ``props[i]``; index ``k + i`` is ``!props[i]`` ("reach anything but
props[i]", docs/logic.md, "Reached and held"). Sequences are int arrays padded with ``pad = 2k``
on the right.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fdo.logic import Literal


class SubgoalSpace:
    def __init__(self, propositions: Sequence[str]):
        self.propositions = tuple(propositions)
        self.k = len(self.propositions)
        self.n = 2 * self.k
        self.pad = self.n
        self._index = {p: i for i, p in enumerate(self.propositions)}

    def index(self, lit: Literal) -> int:
        if lit.name not in self._index:
            raise ValueError(
                f"proposition {lit.name!r} is not in this world "
                f"(it has {', '.join(self.propositions)})"
            )
        return self._index[lit.name] + (self.k if lit.negated else 0)

    def literal(self, idx: int) -> Literal:
        return Literal(self.propositions[idx % self.k], negated=idx >= self.k)

    def encode(self, seq: Sequence[Literal], length: int) -> np.ndarray:
        if len(seq) > length:
            raise ValueError(f"subgoal sequence of length {len(seq)} exceeds the maximum {length}")
        out = np.full(length, self.pad, dtype=np.int64)
        out[: len(seq)] = [self.index(lit) for lit in seq]
        return out

    def reached(self, goals: np.ndarray, labels: np.ndarray) -> np.ndarray:
        """Vectorised "literal reached" (docs/logic.md, "Reached and held") for subgoal indices
        and label masks (`fdo.envs.labels`): ``a`` where ``a`` holds, ``!a`` where some
        proposition other than ``a`` holds (the pad, as ``!`` of no proposition: any event)."""
        goals = np.asarray(goals, dtype=np.int64)
        labels = np.asarray(labels, dtype=np.int64)
        letter = np.where(goals < self.k, goals, goals - self.k)
        bit = np.left_shift(1, np.clip(letter, 0, 62))
        positive = (labels & bit) != 0
        negative = (labels & ~bit) != 0
        return np.where(goals < self.k, positive, negative)

    def sample(
        self, rng: np.random.Generator, n: int, length: int, width: int, p_negated: float
    ) -> np.ndarray:
        """``n`` random training sequences of ``length`` subgoals, padded to ``width``: the
        distribution of ``fdo.logic.sample_sequence`` (each subgoal negated with ``p_negated``,
        its letter uniform among those that do not repeat the previous literal), drawn for all
        ``n`` at once."""
        out = np.full((n, width), self.pad, dtype=np.int64)
        prev_name = np.full(n, -1)
        prev_neg = np.zeros(n, dtype=bool)
        for t in range(length):
            negated = rng.random(n) < p_negated
            clash = (prev_name >= 0) & (prev_neg == negated)  # same polarity: avoid that letter
            name = rng.integers(0, self.k - clash.astype(np.int64))
            name = np.where(clash & (name >= prev_name), name + 1, name)
            out[:, t] = name + self.k * negated
            prev_name, prev_neg = name, negated
        return out


def remaining(seq: np.ndarray, pad: int) -> np.ndarray:
    """xi[1:] of padded sequences (..., W), padded back to width W."""
    return np.concatenate([seq[..., 1:], np.full((*seq.shape[:-1], 1), pad, seq.dtype)], -1)
