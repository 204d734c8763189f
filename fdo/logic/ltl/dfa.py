"""The explored automaton's acceptance and its minimisation (`fdo.logic.ltl.automaton`, steps 3-4):
greatest and least fixpoints over the transition table, and Moore's partition refinement."""

from __future__ import annotations

import numpy as np

from fdo.logic.ltl.progress import DNF, TRUE_DNF


def _acceptance(states: list[DNF], delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = len(states)
    true = np.array([s == TRUE_DNF for s in states])
    # states with an infinite path that avoids `true`: greatest fixpoint
    escapes = ~true
    while True:
        keep = escapes & escapes[delta].any(1)
        if (keep == escapes).all():
            break
        escapes = keep
    accept = ~escapes
    # rejecting: acceptance unreachable (backward closure)
    reach = accept.copy()
    while True:
        more = reach | reach[delta].any(1)
        if (more == reach).all():
            break
        reach = more
    assert len(accept) == n
    return accept, ~reach


def _minimise(delta: np.ndarray, accept: np.ndarray, reject: np.ndarray) -> np.ndarray:
    """Moore's refinement: the block of every state (blocks numbered in order of first state)."""
    block = np.where(accept, 0, np.where(reject, 1, 2))
    while True:
        sig = [(int(block[q]), *block[delta[q]].tolist()) for q in range(len(delta))]
        ids: dict[tuple, int] = {}
        new = np.array([ids.setdefault(s, len(ids)) for s in sig])
        if len(ids) == len(set(block.tolist())):
            return new
        block = new
