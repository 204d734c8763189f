"""The paper's regression targets, each in one function (Appendix A.2)."""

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
