"""What every batched world's ``reset`` and ``reset_where`` check, written once."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


def refuse_actions(a: np.ndarray, bad: np.ndarray, expected: str) -> None:
    """Raise the ValueError that names the invalid actions ``a[bad]`` (the first five) and
    what was ``expected``; nothing if ``bad`` is empty."""
    if len(bad):
        shown = ", ".join(f"env {int(b)}: {a[b].tolist()!r}" for b in bad[:5])
        more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
        raise ValueError(f"invalid actions {shown}{more} (dtype {a.dtype}); {expected}")


def fixed_layouts(
    world, seed: int | None, layouts: Sequence | None, check: Callable
) -> list | None:
    """Reseed ``world.rng`` if ``seed`` is given; return ``layouts`` as a list of one per env,
    each passed through ``check`` (which raises ValueError for a layout the world cannot hold)
    before any env changes, or None for random layouts."""
    if seed is not None:
        world.rng = np.random.default_rng(seed)
    if layouts is None:
        return None
    layouts = list(layouts)
    if len(layouts) != world.num_envs:
        raise ValueError(f"got {len(layouts)} layouts for {world.num_envs} envs")
    for layout in layouts:
        check(layout)  # fail before changing any env
    return layouts


def reset_mask(mask, num_envs: int) -> np.ndarray:
    """``mask`` as a ``(num_envs,)`` bool array; ValueError for another shape."""
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (num_envs,):
        raise ValueError(f"mask must have shape ({num_envs},), got {mask.shape}")
    return mask
