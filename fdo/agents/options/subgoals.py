"""The subgoal set G (paper A.9): every proposition, every negated proposition and, in a world
whose steps may hold several propositions at once, every assignment of several that can occur.

Index ``i < k`` is the literal ``props[i]``; index ``k + i`` is ``!props[i]`` ("reach anything but
props[i]", docs/logic.md, "Reached and held"); index ``2k + j`` is the conjunction
``assignments[j]`` ("reach a step where all of them hold", `fdo.logic.Conjunction`). Each index
is one token that the nets embed (docs/agent.md, "Subgoals of several propositions").
Sequences are int arrays padded with ``pad = 2k + m`` on the right.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from fdo.envs.labels import mask_of
from fdo.logic import Conjunction, Literal


def world_assignments(label_sets: Iterable[Iterable[str]] | None) -> tuple[tuple[str, ...], ...]:
    """The subgoal set's assignments from a world's ``label_sets`` (the sets of propositions
    that can hold together): those of two or more, each sorted, in sorted order."""
    if not label_sets:
        return ()
    return tuple(sorted({tuple(sorted(s)) for s in label_sets if len(set(s)) >= 2}))


class SubgoalSpace:
    def __init__(self, propositions: Sequence[str], assignments: Iterable[Sequence[str]] = ()):
        self.propositions = tuple(propositions)
        self.k = len(self.propositions)
        self.assignments = tuple(tuple(sorted(a)) for a in assignments)
        self.m = len(self.assignments)
        self.n = 2 * self.k + self.m
        self.pad = self.n
        self._index = {p: i for i, p in enumerate(self.propositions)}
        for a in self.assignments:
            unknown = sorted(set(a) - set(self.propositions))
            if len(set(a)) < 2 or unknown:
                raise ValueError(
                    f"assignment {a!r} is not two or more of this world's propositions"
                )
        self._conj = {Conjunction(a): 2 * self.k + j for j, a in enumerate(self.assignments)}
        # the label mask each assignment needs, indexed by goal - 2k
        self._need = np.array(
            [mask_of(a, self.propositions) for a in self.assignments] or [0], dtype=np.int64
        )

    @property
    def assignment_masks(self) -> np.ndarray:
        """The label mask each assignment needs, ``(m,)`` (empty without assignments)."""
        return self._need[: self.m]

    def index(self, lit: Literal | Conjunction) -> int:
        if isinstance(lit, Conjunction):
            if lit not in self._conj:
                known = ", ".join(str(Conjunction(a)) for a in self.assignments) or "none"
                raise ValueError(
                    f"subgoal {lit} is no assignment this world's labels hold (its assignments "
                    f"of several propositions: {known})"
                )
            return self._conj[lit]
        if lit.name not in self._index:
            raise ValueError(
                f"proposition {lit.name!r} is not in this world "
                f"(it has {', '.join(self.propositions)})"
            )
        return self._index[lit.name] + (self.k if lit.negated else 0)

    def knows(self, subgoal) -> bool:
        """Whether ``subgoal`` (a literal or a conjunction) is a subgoal of this set."""
        if isinstance(subgoal, Conjunction):
            return subgoal in self._conj
        return subgoal.name in self._index

    def literal(self, idx: int) -> Literal | Conjunction:
        if idx >= 2 * self.k:
            return Conjunction(self.assignments[idx - 2 * self.k])
        return Literal(self.propositions[idx % self.k], negated=idx >= self.k)

    def encode(self, seq: Sequence[Literal | Conjunction], length: int) -> np.ndarray:
        if len(seq) > length:
            raise ValueError(f"subgoal sequence of length {len(seq)} exceeds the maximum {length}")
        out = np.full(length, self.pad, dtype=np.int64)
        out[: len(seq)] = [self.index(lit) for lit in seq]
        return out

    def reached(self, goals: np.ndarray, labels: np.ndarray) -> np.ndarray:
        """Vectorised "subgoal reached" (docs/logic.md, "Reached and held") for subgoal indices
        and label masks (`fdo.envs.labels`): ``a`` where ``a`` holds, ``!a`` where some
        proposition other than ``a`` holds (the pad, as ``!`` of no proposition: any event),
        an assignment where all of its propositions hold."""
        goals = np.asarray(goals, dtype=np.int64)
        labels = np.asarray(labels, dtype=np.int64)
        letter = np.where(goals < self.k, goals, goals - self.k)
        bit = np.left_shift(1, np.clip(letter, 0, 62))
        positive = (labels & bit) != 0
        negative = (labels & ~bit) != 0
        out = np.where(goals < self.k, positive, negative)
        if self.m:
            conj = (goals >= 2 * self.k) & (goals < self.pad)
            need = self._need[np.clip(goals - 2 * self.k, 0, self.m - 1)]
            out = np.where(conj, (labels & need) == need, out)
        return out

    def sample(
        self, rng: np.random.Generator, n: int, length: int, width: int, p_negated: float
    ) -> np.ndarray:
        """``n`` random training sequences of ``length`` subgoals, padded to ``width``: the
        distribution of ``fdo.logic.sample_sequence`` (each subgoal negated with ``p_negated``,
        its letter uniform among those that do not repeat the previous literal), drawn for all
        ``n`` at once. With assignments, a positive subgoal is uniform among the ``k``
        propositions and the ``m`` assignments (not repeating the previous one)."""
        out = np.full((n, width), self.pad, dtype=np.int64)
        prev_name = np.full(n, -1)
        prev_neg = np.zeros(n, dtype=bool)
        for t in range(length):
            negated = rng.random(n) < p_negated
            choices = np.where(negated, self.k, self.k + self.m)
            clash = (prev_name >= 0) & (prev_neg == negated) & (prev_name < choices)
            name = rng.integers(0, choices - clash.astype(np.int64))
            name = np.where(clash & (name >= prev_name), name + 1, name)
            token = np.where(name < self.k, name + self.k * negated, self.k + name)
            out[:, t] = token
            prev_name, prev_neg = name, negated
        return out


def remaining(seq: np.ndarray, pad: int) -> np.ndarray:
    """xi[1:] of padded sequences (..., W), padded back to width W."""
    return np.concatenate([seq[..., 1:], np.full((*seq.shape[:-1], 1), pad, seq.dtype)], -1)
