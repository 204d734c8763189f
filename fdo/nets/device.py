"""Where the nets run: the CPU (the default) or a CUDA GPU, as Stable-Baselines3's ``device``.

A device is a run option, not a training setting: the worlds, replays and rollouts stay NumPy on
the CPU, the nets and the optimiser's state live on the device, and a tensor moves there where it
enters a net and comes back (``.cpu().numpy()``) where it leaves one. Everything a file holds is
on the CPU (`to_cpu`), so a checkpoint written on a GPU loads on a CPU and the other way round.
On the CPU nothing is copied: ``.to(cpu)`` of a CPU tensor and ``.cpu()`` return the tensor
itself.

``auto``: ``cuda`` if torch sees a CUDA GPU, else ``cpu``; ``cuda`` (``cuda:N``: the N-th GPU)
where torch sees none is an error (`DeviceError`, a ValueError), never a silent fall-back.
"""

from __future__ import annotations

import numpy as np
import torch

DEFAULT_DEVICE = "cpu"
"""What a run uses when no device is given: the CPU, where the project's results were measured
(the small nets of the grid and Navigation agents act on few rows at a time; ``auto`` or
``cuda`` asks for a GPU)."""

DEVICES = "auto, cpu, cuda or cuda:N"
"""The device names `resolve_device` reads, in words."""


class DeviceError(ValueError):
    """A device name that cannot be used here; ``spec`` is the name, ``reason`` says why."""

    def __init__(self, spec: str, reason: str):
        self.spec, self.reason = spec, reason
        super().__init__(f"device {spec!r}: {reason}")


def no_cuda_reason() -> str:
    """Why torch sees no CUDA device: its build, or the machine."""
    if torch.version.cuda is None:
        return f"torch {torch.__version__}, built without CUDA"
    return f"torch {torch.__version__} with CUDA {torch.version.cuda}, no GPU visible"


def resolve_device(device: str | torch.device | None = None) -> torch.device:
    """The ``torch.device`` of a device name (``auto``, ``cpu``, ``cuda``, ``cuda:N``) or
    device; None is `DEFAULT_DEVICE`. A GPU that is not here is a `DeviceError`."""
    if device is None:
        device = DEFAULT_DEVICE
    spec = str(device).strip().lower() if isinstance(device, (str, torch.device)) else None
    if spec is None:
        raise DeviceError(repr(device), f"not a device name; use {DEVICES}")
    if spec == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        dev = torch.device(spec)
    except (RuntimeError, ValueError, TypeError):
        raise DeviceError(spec, f"not a device name; use {DEVICES}") from None
    if dev.type == "cpu":
        return torch.device("cpu")
    if dev.type != "cuda":
        raise DeviceError(spec, f"fdo runs on {DEVICES}")
    if not torch.cuda.is_available():
        raise DeviceError(spec, f"no CUDA device here ({no_cuda_reason()})")
    count = torch.cuda.device_count()
    if dev.index is not None and dev.index >= count:
        raise DeviceError(spec, f"CUDA devices here: cuda:0 to cuda:{count - 1}")
    return dev


def as_device_tensor(x, device: torch.device | None, dtype: torch.dtype | None = None):
    """``x`` (a tensor, a NumPy array or what ``np.asarray`` reads) as a tensor on ``device``
    (None: where a new tensor goes, the CPU), of ``dtype`` if given. A NumPy array on the CPU
    is shared, not copied (``torch.as_tensor``)."""
    if isinstance(x, torch.Tensor):
        return x.to(device=device, dtype=dtype)
    return torch.as_tensor(np.asarray(x), dtype=dtype, device=device)


def to_cpu(obj):
    """Nested dicts, lists and tuples with every tensor on the CPU (what a file holds): the
    containers are rebuilt, tensors already on the CPU kept as they are."""
    if isinstance(obj, torch.Tensor):
        return obj.cpu()
    if isinstance(obj, dict):
        return {k: to_cpu(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [to_cpu(v) for v in obj]
    if isinstance(obj, tuple):
        return tuple(to_cpu(v) for v in obj)
    return obj


__all__ = [
    "DEFAULT_DEVICE",
    "DEVICES",
    "DeviceError",
    "as_device_tensor",
    "no_cuda_reason",
    "resolve_device",
    "to_cpu",
]
