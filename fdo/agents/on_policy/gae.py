"""GAE of the on-policy layer, each piece one function: GAE cut at option (or episode)
boundaries, its bootstrap, the hindsight rows' weight (``fdo.agents.options.ppo``,
``fdo.agents.formula.ppo``; the update itself: `fdo.agents.on_policy.ppo`).

Arrays are time-major, ``(T, N)``: row t of column n is step t of one env (a rollout) or of
one relabelled episode. The on-policy form of eq. 4: an option's return runs until its subgoal
is reached and is then bootstrapped from what follows it, V(s'; xi[1:]) for FDO; so the GAE
trace is cut at every option boundary, and the bootstrap value there switches from the option's
own critic V_g to the continuation (docs/methods/options-ppo.md, "Eq. 4, on-policy").
"""

from __future__ import annotations

import numpy as np


def bootstrap_values(values: np.ndarray, cont: np.ndarray, boot: np.ndarray) -> np.ndarray:
    """The value each step's TD error bootstraps from: V_g(s_{t+1}; xi) = ``values[t + 1]``
    where the same option goes on (``cont``), ``boot`` elsewhere (the continuation at a reached
    subgoal, 0 after the last one, V_g of the last state where the data or the episode is cut).
    """
    following = np.concatenate([values[1:], np.zeros_like(values[:1])], axis=0)
    return np.where(cont, following, boot)


def option_gae(
    rewards: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    cont: np.ndarray,
    gamma: float,
    lam: float,
) -> tuple[np.ndarray, np.ndarray]:
    """GAE (Schulman et al. 2016) with the trace cut where ``cont`` is false:
    delta_t = r_t + gamma next_value_t - V_t;  A_t = delta_t + gamma lam cont_t A_{t+1}.
    Returns the advantages and the critic's targets A_t + V_t (float32)."""
    delta = rewards + gamma * next_values - values
    adv = np.zeros_like(delta, dtype=np.float64)
    carry = np.zeros(delta.shape[1:])
    for t in range(len(delta) - 1, -1, -1):
        carry = delta[t] + gamma * lam * cont[t] * carry
        adv[t] = carry
    return adv.astype(np.float32), (adv + values).astype(np.float32)


def hindsight_weight(logp_relabelled: np.ndarray, logp_behaviour: np.ndarray, clip: float):
    """The truncated importance weight of a relabelled row, min(clip, pi_old(a | s; xi') /
    mu(a | s; xi)): how likely the current policy, told the achieved sequence xi', is to take
    the action the behaviour policy (an older policy, told xi) took (truncated as in Retrace /
    V-trace, so no row weighs more than ``clip``)."""
    return np.minimum(clip, np.exp(np.minimum(logp_relabelled - logp_behaviour, 50.0))).astype(
        np.float32
    )


def columns(lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where the rows of episodes laid end to end go in a time-major ``(max length, episodes)``
    array: (time index, column) per row."""
    col = np.repeat(np.arange(len(lengths)), lengths)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    t = np.arange(int(lengths.sum())) - np.repeat(starts, lengths)
    return t, col
