"""Critics (paper A.9, Figure 12): option critic Q_g(s, a; xi), multi-step value V(s; xi), and the
formula-conditioned Q(s, a; phi) of the GCN-LTL / GRU-LTL baselines (A.4)."""

from __future__ import annotations

import torch
from torch import nn

from fdo.nets.formula import make_formula_encoder
from fdo.nets.perception import perception_for
from fdo.nets.sequence import make_sequence_encoder


def _mlp(inp: int, hidden: tuple[int, ...], out: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(inp, h), nn.ReLU()]
        inp = h
    layers.append(nn.Linear(inp, out))
    return nn.Sequential(*layers)


class GoalPlanes(nn.Module):
    """Where subgoals hold, drawn as image planes (``goal_planes``; not in the paper).

    For subgoal indices (B, h) of the subgoal set G (``i < k``: letter i; ``k + i``: any letter
    but i; ``2k``: padding) and an observation whose ``letter_channels`` mark each letter's
    cells, plane j is 1 on the cells that satisfy subgoal j (0 everywhere for padding).
    """

    def __init__(self, letter_channels, n_subgoals: int):
        super().__init__()
        k = len(letter_channels)
        if n_subgoals != 2 * k:
            raise ValueError(f"{n_subgoals} subgoals do not fit {k} letter channels")
        table = torch.zeros(n_subgoals + 1, k)
        table[:k] = torch.eye(k)
        table[k : 2 * k] = 1 - torch.eye(k)
        self.register_buffer("table", table, persistent=False)
        self.channels = list(letter_channels)

    def forward(self, obs: torch.Tensor, subgoals: torch.Tensor) -> torch.Tensor:
        letters = obs[:, self.channels].float()
        return torch.einsum("bkhw,bjk->bjhw", letters, self.table[subgoals])


def _leading(seq: torch.Tensor, h: int, pad: int) -> torch.Tensor:
    """The first ``h`` columns of a padded sequence batch, padded further if it is narrower."""
    if seq.shape[1] >= h:
        return seq[:, :h]
    fill = torch.full((len(seq), h - seq.shape[1]), pad, device=seq.device)
    return torch.cat([seq, fill], dim=1)


def _with_planes(obs_shape, planes: int):
    if planes and len(obs_shape) != 3:
        raise ValueError(
            f"goal_planes={planes}: goal planes are image channels, and observations of shape "
            f"{tuple(obs_shape)} are vectors (read by an MLP): goal_planes must be 0"
        )
    c, *rest = obs_shape
    return (c + planes, *rest)


class OptionCritic(nn.Module):
    """Q_g(s, a; xi): CNN(s) ++ one-hot(g) ++ enc(xi) -> MLP [64, 64, |A|] (a vector
    observation: the MLP perception of `fdo.nets.perception.VectorMLP` for the CNN).

    With ``use_future=False`` (the myopic Option baseline, A.4) there is no sequence module and
    xi is ignored; with ``use_goal=False`` no subgoal input (`SequenceValue`).
    """

    def __init__(
        self,
        obs_shape,
        n_subgoals: int,
        n_actions: int,
        encoder: str = "gcn",
        use_future: bool = True,
        hidden=(64, 64),
        gcn_steps: int = 8,
        dim: int = 32,
        bf16: bool = False,
        goal_planes: int = 0,
        letter_channels=(),
        use_goal: bool = True,
    ):
        super().__init__()
        self.n_subgoals = n_subgoals
        self.use_goal = use_goal
        # the myopic critic sees no future, so at most its own subgoal is drawn
        self.n_planes = goal_planes if use_future else min(goal_planes, 1)
        self.planes = GoalPlanes(letter_channels, n_subgoals) if self.n_planes else None
        self.perception = perception_for(_with_planes(obs_shape, self.n_planes), bf16)
        self.use_future = use_future
        self.encoder = (
            make_sequence_encoder(encoder, n_subgoals, dim, gcn_steps) if use_future else None
        )
        width = self.perception.out_dim + (n_subgoals if use_goal else 0)
        width += self.encoder.out_dim if use_future else 0
        self.head = _mlp(width, tuple(hidden), n_actions)

    def forward(
        self, obs: torch.Tensor, goal: torch.Tensor | None, future: torch.Tensor
    ) -> torch.Tensor:
        if self.planes is not None:
            seq = future if goal is None else torch.cat([goal[:, None], future], 1)
            lead = _leading(seq, self.n_planes, self.n_subgoals)
            obs = torch.cat([obs.float(), self.planes(obs, lead)], dim=1)
        parts = [self.perception(obs)]
        if self.use_goal:
            parts.append(nn.functional.one_hot(goal, self.n_subgoals).float())
        if self.encoder is not None:
            parts.append(self.encoder(future))
        return self.head(torch.cat(parts, dim=1))


class SequenceValue(OptionCritic):
    """V(s; xi): the critic's architecture without the subgoal input (A.9), one output.
    V(s; empty) = 0. Takes `OptionCritic`'s settings (``hidden``, ``gcn_steps``, ``dim``,
    ``bf16``, ``goal_planes``, ``letter_channels``)."""

    def __init__(self, obs_shape, n_subgoals: int, encoder: str = "gcn", **settings):
        super().__init__(obs_shape, n_subgoals, 1, encoder, True, use_goal=False, **settings)
        self.pad = n_subgoals

    def forward(self, obs: torch.Tensor, seq: torch.Tensor) -> torch.Tensor:
        v = super().forward(obs, None, seq).squeeze(1)
        return v * (seq[:, 0] != self.pad).float()


class FormulaCritic(nn.Module):
    """Q(s, a; phi) of the formula-conditioned baselines (A.4, A.9): CNN(s) ++ enc(phi) -> MLP
    [64, 64, |A|], with an R-GCN ("gcn", GCN-LTL) or GRU ("gru", GRU-LTL) formula encoder."""

    def __init__(
        self,
        obs_shape,
        n_actions: int,
        propositions,
        encoder: str = "gcn",
        hidden=(64, 64),
        gcn_steps: int = 8,
        dim: int = 32,
        bf16: bool = False,
    ):
        super().__init__()
        self.perception = perception_for(obs_shape, bf16)
        self.encoder = make_formula_encoder(encoder, propositions, dim, gcn_steps)
        self.head = _mlp(self.perception.out_dim + self.encoder.out_dim, tuple(hidden), n_actions)

    def forward(self, obs: torch.Tensor, formulas) -> torch.Tensor:
        return self.head(torch.cat([self.perception(obs), self.encoder(formulas)], dim=1))
