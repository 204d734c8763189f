"""The paper's regression targets and every departure from them, each in one function.

Eq. 2 (`v_target`) and eq. 4 (`q_target`) as written in Appendix A.2; what each method pays at a
reached subgoal; and the safeguards that are not in the paper (target clipping, the V floor,
the return bound), each named by its `TrainConfig` switch. `fdo.agents.options.dqn.trainer`
calls them.
"""

from __future__ import annotations

import torch


def q_target(
    rewards: torch.Tensor,
    beta: torch.Tensor,
    next_value: torch.Tensor,
    next_q: torch.Tensor,
    gamma: float,
) -> torch.Tensor:
    """Eq. 4: r + gamma beta_g(s') V(s'; xi) + gamma (1 - beta_g(s')) max_a' Q_g^-(s', a'; xi).

    ``next_value`` is V^-(s'; future) (0 for an empty future, so reaching the last subgoal
    leaves just r, which holds R_F); ``next_q`` is the lagged critic's value of s' under the
    same option (already maximised over a', or double-DQN evaluated).
    """
    return rewards + gamma * beta * next_value + gamma * (1.0 - beta) * next_q


def v_target(
    mc_sub: torch.Tensor,
    boot_steps: torch.Tensor,
    boot_value: torch.Tensor,
    has_boot: torch.Tensor,
    own_value: torch.Tensor,
    mc_end: torch.Tensor,
    gamma: float,
) -> torch.Tensor:
    """Eq. 2: max{ V_MC(t, t') + gamma^(t'-t) V^-(s_t'; xi[1:]),  V_MC(t, T) }.

    If the next subgoal is never reached in the trajectory the first term is V^-(s_t; xi)
    itself (A.2, text after eq. 2). ``mc_sub`` sums the rewards r_t .. r_{t'-1} that lead into
    s_t' (the printed sum's upper limit t' is read as the step that enters s_t').
    """
    td = mc_sub + gamma ** boot_steps.float() * boot_value
    first = torch.where(has_boot, td, own_value)
    return torch.maximum(first, mc_end)


# ---------------------------------------------------------------------- what eq. 4 pays at g
# The paper's eq. 4 bootstraps an option that reaches its subgoal from V(s'; xi[1:]). This
# project, like DQN, reads it from the lagged V^- (the online V would chase its own targets);
# the methods differ only in what stands there.


def myopic_reward(beta: torch.Tensor, reward_final: float, step_cost: float) -> torch.Tensor:
    """The Option baseline's reward (A.4): each option is paid R_F for its own subgoal and ends
    there, so what comes after it is worth 0 to it (its continuation value is zero)."""
    return beta * reward_final - step_cost


def no_value_continuation(
    n: int, reached_rows: torch.Tensor, next_option_q: torch.Tensor
) -> torch.Tensor:
    """The No-value ablation's stand-in for V^-(s'; xi[1:]) in eq. 4: the next option's own
    greedy estimate max_a Q^-_{xi[1]}(s', a; xi[2:]) (``next_option_q``, already maximised) on
    the ``reached_rows`` of a batch of ``n``, whose subgoal was reached; 0 elsewhere."""
    out = torch.zeros(n, device=next_option_q.device)
    out[reached_rows] = next_option_q
    return out


# ---------------------------------------------------------------------- not in the paper
def lowest_return(gamma: float, step_cost: float) -> float:
    """The worst return of any option: -c every step forever, -c / (1 - gamma)."""
    return -step_cost / (1 - gamma)


def highest_return(reward_final: float, step_cost: float) -> float:
    """The best return of any option: R_F on its first step, R_F - c."""
    return reward_final - step_cost


def clip_target(target: torch.Tensor, gamma: float, reward_final: float, step_cost: float):
    """``clip_targets``: keep a Q or V target within the returns an option can have (as HER
    does), so that bootstrapping cannot ratchet eq. 2's max above R_F."""
    return target.clamp(lowest_return(gamma, step_cost), highest_return(reward_final, step_cost))


def v_floor(target: torch.Tensor, greedy_q: torch.Tensor) -> torch.Tensor:
    """``v_q_floor``: eq. 2's target raised to the lagged critic's greedy value of the same
    state and sequence, max_a Q^-_{xi[0]}(s, a; xi[1:]), so V does not lag what the greedy
    options achieve (eq. 2 learns from epsilon-greedy, relabelled trajectories)."""
    return torch.maximum(target, greedy_q)


def return_bound(
    reached: torch.Tensor,
    steps_to_subgoal: torch.Tensor,
    return_to_subgoal: torch.Tensor,
    myopic: bool,
    gamma: float,
    reward_final: float,
    step_cost: float,
) -> torch.Tensor:
    """``q_return_bound``: a lower bound of Q(s_t, a_t) from the stored trajectory itself (in a
    deterministic world its return is achievable; He et al. 2017), on the rows where that
    return is exact; elsewhere the lowest return, i.e. no bound.

    Myopic options earn -c per step and R_F at their own subgoal, reached after k steps:
    -c (1 - gamma^k) / (1 - gamma) + gamma^(k-1) R_F. Options with a future have an exact return
    only for the last subgoal (V^-(s_t'; empty) = 0), where it is ``return_to_subgoal``
    (V_MC(t, t') of eq. 2); the caller passes ``reached`` true only on those rows.
    """
    if myopic:
        k = steps_to_subgoal.float()
        ret = -step_cost * (1 - gamma**k) / (1 - gamma) + gamma ** (k - 1) * reward_final
    else:
        ret = return_to_subgoal
    lowest = torch.tensor(lowest_return(gamma, step_cost), device=ret.device)
    return torch.where(reached, ret, lowest)
