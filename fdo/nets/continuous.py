"""Networks for continuous worlds (paper A.9, Navigation): vector perception, the Gaussian option
actor pi_g(a | s; xi), the option critic V_g(s; xi) and the multi-step value V(s; xi).

All three share one layout (Figure 12): perception MLP [256, 256] (ReLU) on the observation,
++ one-hot(g) (not for V), ++ the future xi encoded by the chain GCN (or the GRU), then a head
MLP [64, 64]. The critics' heads are ReLU with one output; the actor's is Tanh (A.9: "the same
architecture as the critic except the Tanh activation"), and two separate linear layers give
the Gaussian's mean and standard deviation. Weights start orthogonal (sqrt 2 gain in hidden
layers, 0.01 on the actor's mean, 1 on the value outputs: the usual PPO recipe). A sample u of
the Gaussian reaches the world clipped to the action box, or squashed by tanh (`to_world`,
with the entropy its bonus rewards in `action_entropy`).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from fdo.nets.rows import RowLinear
from fdo.nets.sequence import make_sequence_encoder

MIN_STD = 1e-3
"""Floor of the actor's standard deviation."""


def _orthogonal(layer: nn.Linear, gain: float) -> nn.Linear:
    nn.init.orthogonal_(layer.weight, gain)
    nn.init.zeros_(layer.bias)
    return layer


def mlp(inp: int, hidden: tuple[int, ...], activation: type[nn.Module]) -> nn.Sequential:
    """Linear + activation per hidden width (no output layer); orthogonal, gain sqrt 2."""
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [_orthogonal(RowLinear(inp, h), math.sqrt(2)), activation()]
        inp = h
    return nn.Sequential(*layers)


class RunningNorm(nn.Module):
    """Observation normalisation by running mean and variance (CleanRL's recipe; not in the
    paper): ``clip((x - mean) / sqrt(var + 1e-8), -clip, clip)``. The statistics are buffers
    (they travel with the weights) and change only when `update` is called: the PPO learner
    calls it after each update, so a rollout is collected and replayed under one fixed map."""

    def __init__(self, dim: int, clip: float = 10.0, raw: slice | None = None):
        """``raw``: columns passed through as they are (the goal rings' lidar, bounded in
        [0, 1], so a ring reads the same for every colour and a rare near zone does not reach
        the head as a clipped outlier)."""
        super().__init__()
        self.clip = clip
        self.raw = raw
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("var", torch.ones(dim, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(1e-4, dtype=torch.float64))
        self._cache()

    def _cache(self) -> None:
        self._shift = self.mean.float()
        self._scale = (self.var + 1e-8).rsqrt().float()
        self._low, self._high = torch.full_like(self._shift, -self.clip), None
        if self.raw is not None:
            self._shift[self.raw], self._scale[self.raw] = 0.0, 1.0
            self._low[self.raw] = -torch.inf
        self._high = -self._low

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge the mean and variance of the rows of ``x`` (Chan et al.'s parallel formula);
        ``x`` is moved to the statistics' device (a rollout's observations are on the CPU)."""
        x = x.to(self.mean.device).reshape(-1, x.shape[-1]).double()
        n = x.shape[0]
        mean, var = x.mean(0), x.var(0, unbiased=False)
        total = self.count + n
        delta = mean - self.mean
        m2 = self.var * self.count + var * n + delta**2 * self.count * n / total
        self.mean.copy_(self.mean + delta * n / total)
        self.var.copy_(m2 / total)
        self.count.copy_(total)
        self._cache()

    def _load_from_state_dict(self, *args, **kwargs) -> None:
        super()._load_from_state_dict(*args, **kwargs)
        self._cache()

    def _apply(self, fn, recurse=True):
        """``.to(device)`` and the like move the buffers; the map cached from them follows."""
        out = super()._apply(fn, recurse)
        self._cache()
        return out

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = (x - self._shift) * self._scale
        if self.raw is None:
            return y.clamp(-self.clip, self.clip)
        return torch.minimum(torch.maximum(y, self._low), self._high)


class GoalRings(nn.Module):
    """The lidar rings of the first ``n`` subgoals of a sequence, as input channels shared by
    all subgoals (``goal_planes`` on a continuous world; not in the paper, A.9 has the one-hot
    only): the continuous counterpart of the grid's goal planes.

    ``rings = (start, k, bins)``: the observation holds one ``bins``-bin ring per proposition,
    in proposition order, from column ``start``. For subgoal index ``i < k`` the channel is the
    ring of colour ``i``; for ``k + i`` ("any zone but colour i") the bin-wise max over the
    other colours' rings, what the subgoal allows; padding gives zeros. A net that reads these
    sees "where my zone is" at first order, whatever the colour.
    """

    def __init__(self, rings: tuple[int, int, int], n: int):
        super().__init__()
        self.start, self.k, self.bins = (int(v) for v in rings)
        self.n = int(n)
        allowed = torch.zeros(2 * self.k + 1, self.k, dtype=torch.bool)
        allowed[: self.k] = torch.eye(self.k, dtype=torch.bool)
        allowed[self.k : 2 * self.k] = ~torch.eye(self.k, dtype=torch.bool)
        self.register_buffer("allowed", allowed, persistent=False)
        self.out_dim = self.n * self.bins

    def forward(self, x: torch.Tensor, seq: torch.Tensor) -> torch.Tensor:
        B = len(x)
        rings = x[:, self.start : self.start + self.k * self.bins].reshape(B, 1, self.k, self.bins)
        head = seq[:, : self.n]
        if head.shape[1] < self.n:  # a narrower batch: pad it
            pad = torch.full(
                (B, self.n - head.shape[1]), 2 * self.k, dtype=seq.dtype, device=seq.device
            )
            head = torch.cat([head, pad], dim=1)
        mask = self.allowed[head].unsqueeze(-1)  # (B, n, k, 1)
        best = rings.masked_fill(~mask, -torch.inf).amax(2)  # (B, n, bins)
        best = torch.where(mask.any(2), best, torch.zeros_like(best))
        return best.reshape(B, self.out_dim)


class _Conditioned(nn.Module):
    """perception(s) [++ one-hot(g)] [++ enc(future)] [++ rings of xi[:n]] -> head MLP: the
    trunk of all three nets."""

    def __init__(
        self,
        obs_dim: int,
        n_subgoals: int,
        encoder: str,
        use_goal: bool,
        use_future: bool,
        perception: tuple[int, ...],
        hidden: tuple[int, ...],
        activation: type[nn.Module],
        gcn_steps: int,
        dim: int = 32,
        rings: tuple[int, int, int] | None = None,
        n_rings: int = 0,
    ):
        super().__init__()
        self.n_subgoals = n_subgoals
        self.use_goal = use_goal
        self.perception = mlp(obs_dim, tuple(perception), nn.ReLU)
        width = perception[-1] if perception else obs_dim
        self.encoder = (
            make_sequence_encoder(encoder, n_subgoals, dim, gcn_steps) if use_future else None
        )
        width += (n_subgoals if use_goal else 0) + (self.encoder.out_dim if use_future else 0)
        if n_rings and rings is None:
            raise ValueError("goal rings need the observation's ring layout (start, k, bins)")
        # the myopic Option baseline (no future) sees its own subgoal's ring only
        n_rings = n_rings if (use_future or not use_goal) else min(n_rings, 1)
        self.rings = GoalRings(rings, n_rings) if n_rings else None
        width += self.rings.out_dim if self.rings is not None else 0
        self.head = mlp(width, tuple(hidden), activation)
        self.out_dim = hidden[-1] if hidden else width

    def trunk(self, obs: torch.Tensor, goal: torch.Tensor | None, future: torch.Tensor | None):
        parts = [self.perception(obs)]
        if self.use_goal:
            parts.append(nn.functional.one_hot(goal, self.n_subgoals).float())
        if self.encoder is not None:
            parts.append(self.encoder(future))
        if self.rings is not None:
            seq = future if goal is None else torch.cat([goal[:, None], future], dim=1)
            parts.append(self.rings(obs, seq))
        return self.head(torch.cat(parts, dim=1))


class GaussianActor(_Conditioned):
    """pi_g(a | s; xi): a Gaussian over the action vector; mean and std from two linear layers
    on the Tanh head (A.9). ``use_future=False``: the myopic Option baseline's actor."""

    def __init__(
        self,
        obs_dim: int,
        n_subgoals: int,
        action_dim: int,
        encoder: str = "gcn",
        use_future: bool = True,
        perception=(256, 256),
        hidden=(64, 64),
        gcn_steps: int = 8,
        max_std: float | None = None,
        mean: str = "linear",
        rings: tuple[int, int, int] | None = None,
        n_rings: int = 0,
    ):
        super().__init__(
            obs_dim, n_subgoals, encoder, True, use_future, perception, hidden, nn.Tanh,
            gcn_steps, rings=rings, n_rings=n_rings,
        )  # fmt: skip
        if mean not in ("linear", "tanh"):
            raise ValueError(f"the actor's mean is linear or tanh, got {mean!r}")
        self.max_std, self.tanh_mean = max_std, mean == "tanh"
        self.mean = _orthogonal(RowLinear(self.out_dim, action_dim), 0.01)
        self.std = _orthogonal(RowLinear(self.out_dim, action_dim), 0.01)
        if max_std is None:  # softplus(x) + MIN_STD, 1 at the start (DeepLTL's actor)
            bias = math.log(math.e - 1)
        else:  # MIN_STD + (max_std - MIN_STD) sigmoid(x), 0.8 max_std at the start
            bias = math.log(0.8 / 0.2)
        nn.init.constant_(self.std.bias, bias)

    def forward(self, obs, goal, future) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.trunk(obs, goal, future)
        mean, x = self.mean(h), self.std(h)
        if self.tanh_mean:  # within the action box: only the std can sharpen the action
            mean = torch.tanh(mean)
        if self.max_std is None:
            return mean, nn.functional.softplus(x) + MIN_STD
        return mean, MIN_STD + (self.max_std - MIN_STD) * torch.sigmoid(x)


class OptionValue(_Conditioned):
    """V_g(s; xi): the option critic of the on-policy learner (A.1), one value per row."""

    def __init__(
        self,
        obs_dim: int,
        n_subgoals: int,
        encoder: str = "gcn",
        use_future: bool = True,
        perception=(256, 256),
        hidden=(64, 64),
        gcn_steps: int = 8,
        rings: tuple[int, int, int] | None = None,
        n_rings: int = 0,
        use_goal: bool = True,
    ):
        super().__init__(
            obs_dim, n_subgoals, encoder, use_goal, use_future, perception, hidden, nn.ReLU,
            gcn_steps, rings=rings, n_rings=n_rings,
        )  # fmt: skip
        self.out = _orthogonal(RowLinear(self.out_dim, 1), 1.0)

    def forward(self, obs, goal, future) -> torch.Tensor:
        return self.out(self.trunk(obs, goal, future)).squeeze(1)


class VectorSequenceValue(OptionValue):
    """V(s; xi): the multi-step value (A.2) on vector observations, the option critic without
    the subgoal input (A.9); V(s; empty) = 0 by construction. Takes `OptionValue`'s trunk
    settings (``perception``, ``hidden``, ``gcn_steps``, ``rings``, ``n_rings``)."""

    def __init__(self, obs_dim: int, n_subgoals: int, encoder: str = "gcn", **trunk):
        super().__init__(obs_dim, n_subgoals, encoder, True, use_goal=False, **trunk)
        self.pad = n_subgoals

    def forward(self, obs: torch.Tensor, seq: torch.Tensor) -> torch.Tensor:
        v = self.out(self.trunk(obs, None, seq)).squeeze(1)
        return v * (seq[:, 0] != self.pad).float()


def gaussian_log_prob(mean: torch.Tensor, std: torch.Tensor, actions: torch.Tensor):
    """log N(actions; mean, diag(std^2)), summed over the action dimensions."""
    z = (actions - mean) / std
    return (-0.5 * z**2 - std.log() - 0.5 * math.log(2 * math.pi)).sum(-1)


def gaussian_entropy(std: torch.Tensor) -> torch.Tensor:
    """Entropy of the diagonal Gaussian, summed over the action dimensions."""
    return (0.5 + 0.5 * math.log(2 * math.pi) + std.log()).sum(-1)


def to_world(u, squash: str):
    """The world's action in [-1, 1] of the Gaussian sample ``u`` (NumPy or torch): ``clip``
    (the paper's and DeepLTL's form) or ``tanh`` (SAC's squashed Gaussian)."""
    if squash == "tanh":
        return torch.tanh(u) if isinstance(u, torch.Tensor) else np.tanh(u)
    return u.clamp(-1.0, 1.0) if isinstance(u, torch.Tensor) else np.clip(u, -1.0, 1.0)


def action_entropy(
    mean, std, squash: str, noise: torch.Tensor | None = None, std_cap: float | None = None
) -> torch.Tensor:
    """The entropy the PPO bonus rewards: the Gaussian's for ``clip``; for ``tanh`` the squashed
    action's, H(tanh U) = H(U) + E[log(1 - tanh(U)^2)], the expectation estimated at one
    reparameterised sample u = mean + std * noise (at the mean if ``noise`` is None). Unlike
    the Gaussian's it is bounded (by the uniform's, log 2 per dimension), so the bonus cannot
    widen the std without end once the world saturates the action. ``std_cap`` (``clip``
    only): the Gaussian's entropy with each std counted up to the cap, so that past it the bonus
    has no gradient."""
    if squash != "tanh":
        return gaussian_entropy(std if std_cap is None else std.clamp(max=std_cap))
    h = gaussian_entropy(std)
    u = mean if noise is None else mean + std * noise
    log_jacobian = 2.0 * (math.log(2.0) - u - nn.functional.softplus(-2.0 * u))
    return h + log_jacobian.sum(-1)


__all__ = [
    "GaussianActor",
    "GoalRings",
    "OptionValue",
    "RunningNorm",
    "VectorSequenceValue",
    "action_entropy",
    "gaussian_entropy",
    "gaussian_log_prob",
    "mlp",
    "to_world",
]
