"""The automaton's exploration, acceptance and minimisation (`fdo.logic.ltl.automaton`, steps
2-4): progression breadth first over every event, greatest and least fixpoints over the
transition table, and Moore's partition refinement."""

from __future__ import annotations

import numpy as np

from fdo.logic.ltl.progress import DNF, TRUE_DNF, _Budget, _progress_dnf
from fdo.logic.ttl.formula import FormulaError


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


def _explore(start: DNF, events: tuple[frozenset[str], ...]):
    states, ids, rows = [start], {start: 0}, []
    i = 0
    while i < len(states):
        row = []
        for e in events:
            _Budget.spend(1 + sum(len(t) for t in states[i]))
            t = _progress_dnf(states[i], e)
            if t not in ids:
                if len(states) >= _max_states():
                    raise FormulaError(
                        f"the task's automaton exceeds MAX_STATES = {_max_states()} states"
                    )
                ids[t] = len(states)
                states.append(t)
            row.append(ids[t])
        rows.append(row)
        i += 1
    return states, np.array(rows, dtype=np.int64)


def _max_states() -> int:
    from fdo.logic.ltl import automaton

    return automaton.MAX_STATES  # read at call time: tests lower it
