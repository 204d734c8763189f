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


def checked_actions(a: np.ndarray, n: int, num_envs: int) -> np.ndarray:
    """``a`` as int64 actions if it holds one valid action in ``0..n-1`` per env, else
    ValueError naming the bad ones and the allowed range (the slow path of a discrete world's
    ``step``): booleans and numbers of another type (even ``2.0``) are no actions."""
    B = num_envs
    expected = f"expected one integer action in 0..{n - 1} per env"
    if a.shape != (B,):
        raise ValueError(f"actions must have shape ({B},), got {a.shape}; {expected}")
    if a.dtype.kind in "iu":
        bad = np.flatnonzero((a < 0) | (a >= n))
    elif a.dtype.kind == "b":
        bad = np.arange(B)  # True/False are no actions
    else:
        try:
            x = a.astype(np.float64)
        except (TypeError, ValueError):
            bad = np.arange(B)
        else:
            with np.errstate(invalid="ignore"):
                bad = np.flatnonzero(~((x >= 0) & (x < n) & (x == np.floor(x))))
            if not len(bad):  # whole numbers of another type, e.g. 2.0
                bad = np.arange(B)
    refuse_actions(a, bad, expected)
    return a.astype(np.int64)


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
