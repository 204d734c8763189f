"""Perception: for image observations the paper's CNN (A.9: 3 conv layers, 16/32/64 channels,
stride 1); for vector observations (your own Gymnasium env, docs/envs.md "Your own world") an
MLP of two hidden layers of 128 ReLU units (not in the paper)."""

from __future__ import annotations

import torch
from torch import nn


class CNN(nn.Module):
    """Three stride-1 convolutions with kernel sizes 2, 3 and 4 (A.9 gives l in {2, 3, 4}).

    On the 7x7 egocentric Letter view the last layer sees the whole grid (7 -> 6 -> 4 -> 1).
    Input is uint8 channels-first; it is cast to float here so the buffer can stay compact.
    With ``bf16`` the convolutions run under bfloat16 autocast (weights stay float32, the
    features are returned as float32; ``cnn_bf16``, for large views on CPUs with AMX:
    docs/decisions.md, "Where does a DQN update's time go?").
    """

    def __init__(
        self,
        obs_shape: tuple[int, int, int],
        channels=(16, 32, 64),
        kernels=(2, 3, 4),
        bf16: bool = False,
    ):
        super().__init__()
        self.bf16 = bf16
        c, h, w = obs_shape
        if min(h, w) < sum(k - 1 for k in kernels) + 1:
            raise ValueError(f"observation {obs_shape} is too small for kernels {kernels}")
        layers: list[nn.Module] = []
        for out, k in zip(channels, kernels):
            layers += [nn.Conv2d(c, out, kernel_size=k, stride=1), nn.ReLU()]
            c = out
        self.net = nn.Sequential(*layers, nn.Flatten())
        self.last_is_linear = False
        with torch.no_grad():
            self.out_dim = int(self._features(torch.zeros(1, *obs_shape)).shape[1])
        self.last_is_linear = self._whole_last_kernel()

    def _whole_last_kernel(self) -> bool:
        """A last kernel as large as its input leaves one cell: that layer is a Linear over the
        flattened input, whose backward is cheaper than mkldnn's convolution backward at this
        size (docs/agent.md, "Networks"). Same weights."""
        return self.out_dim == self.convs[-1].out_channels

    def __setstate__(self, state: dict) -> None:  # modules pickled before the Linear path
        super().__setstate__(state)
        if "last_is_linear" not in self.__dict__:
            self.last_is_linear = self._whole_last_kernel()

    @property
    def convs(self) -> list[nn.Conv2d]:
        return [m for m in self.net if isinstance(m, nn.Conv2d)]

    def _features(self, x: torch.Tensor) -> torch.Tensor:
        convs = self.convs
        last = len(convs) - 1
        for i, conv in enumerate(convs):
            if i == last and self.last_is_linear:
                x = nn.functional.linear(x.flatten(1), conv.weight.flatten(1), conv.bias)
            else:
                x = conv(x)
            x = torch.relu(x)
        return x.flatten(1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if self.bf16:
            with torch.autocast(obs.device.type, dtype=torch.bfloat16):
                return self._features(obs.float()).float()
        return self._features(obs.float())


class VectorMLP(nn.Module):
    """Perception of a vector observation: ``hidden`` Linear + ReLU layers (two of 128 units);
    the features are the last layer's ``out_dim`` activations. Input of any dtype is cast to
    float32."""

    def __init__(self, dim: int, hidden=(128, 128)):
        super().__init__()
        layers: list[nn.Module] = []
        for width in hidden:
            layers += [nn.Linear(dim, width), nn.ReLU()]
            dim = width
        self.net = nn.Sequential(*layers)
        self.out_dim = int(dim)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs.float())


VECTOR_HIDDEN = (128, 128)
"""The hidden widths of `VectorMLP`, the perception of vector observations."""


def perception_for(obs_shape: tuple[int, ...], bf16: bool = False) -> nn.Module:
    """The perception module for an observation space: the paper's CNN for images (A.9),
    `VectorMLP` for vectors (``bf16`` is the CNN's only)."""
    if len(obs_shape) == 3:
        return CNN(tuple(obs_shape), bf16=bf16)
    if len(obs_shape) == 1 and obs_shape[0] >= 1:
        return VectorMLP(int(obs_shape[0]), VECTOR_HIDDEN)
    raise ValueError(f"no perception module for observations of shape {obs_shape}")
