"""Unsafe-symbol avoidance (Algorithm 2, line 8): actions whose value of *reaching* an unsafe
symbol q is high, Q_q(s, a; empty) >= kappa, come "too close" to q and are masked.

Calibration of kappa. With -c per step, R_F on reaching q and discount gamma, an exact critic of
the option "reach q" is worth R_F - c for an action that enters q at once, and
-c + gamma (R_F - c) for one that needs two steps. kappa is the midpoint of the two, so an action
is masked iff the critic believes it steps onto q right away: the tightest mask that still forbids
every violation. (Letter, 7x7: 0.99 vs 0.9701, kappa = 0.980.) `mask_accuracy` measures how well a
trained critic separates the two on real layouts; benchmarks/bench_planner.py reports it.
"""

from __future__ import annotations

import numpy as np


def default_kappa(gamma: float, step_cost: float, reward_final: float) -> float:
    one = reward_final - step_cost
    two = -step_cost + gamma * one
    return 0.5 * (one + two)


def safe_actions(unsafe_q: np.ndarray, kappa: float) -> tuple[np.ndarray, np.ndarray]:
    """From Q_q(s, a; empty) of shape (n_unsafe, A): (allowed mask (A,), fallback scores (A,)).

    If every action is masked the planner takes the least dangerous one, the action whose
    highest unsafe value is lowest (defined fallback; the paper leaves this case open).
    """
    if unsafe_q.shape[0] == 0:
        return np.ones(unsafe_q.shape[1], dtype=bool), np.zeros(unsafe_q.shape[1])
    danger = unsafe_q.max(0)
    return danger < kappa, danger
