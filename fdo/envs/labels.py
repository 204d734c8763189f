"""Labels: what the world seam says holds after a step, as a set of propositions.

A batch's labels are an ``(num_envs,)`` int64 array of bit masks: bit ``i`` is set when
``propositions[i]`` holds, 0 when none does. Any number of propositions may hold at once (up to
`MAX_PROPOSITIONS`); the grid and zone worlds set at most one bit. `symbols_of` reads a mask back
as the frozenset of names the logic progresses on.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import lru_cache

import numpy as np

MAX_PROPOSITIONS = 62
"""The most propositions a world may have: one bit each of an int64 mask."""


def masks_of_indices(index: np.ndarray) -> np.ndarray:
    """Masks of one-proposition labels given as indices (-1: none)."""
    index = np.asarray(index, dtype=np.int64)
    return np.where(index >= 0, np.left_shift(1, np.maximum(index, 0)), 0).astype(np.int64)


def mask_of(symbols: Iterable[str], propositions: Sequence[str]) -> int:
    """The mask of the names ``symbols`` over ``propositions`` (``ValueError`` for another)."""
    mask = 0
    for s in symbols:
        try:
            mask |= 1 << propositions.index(s)
        except ValueError:
            raise ValueError(
                f"{s!r} is not a proposition of this world (its propositions: "
                f"{', '.join(propositions)})"
            ) from None
    return mask


def symbols_of(mask: int, propositions: tuple[str, ...]) -> frozenset[str]:
    """The names whose bits ``mask`` sets."""
    return _symbols(int(mask), tuple(propositions))


@lru_cache(maxsize=1 << 14)
def _symbols(mask: int, propositions: tuple[str, ...]) -> frozenset[str]:
    return frozenset(p for i, p in enumerate(propositions) if mask >> i & 1)


def check_propositions(propositions: Sequence[str]) -> None:
    if len(propositions) > MAX_PROPOSITIONS:
        raise ValueError(
            f"a world may have at most {MAX_PROPOSITIONS} propositions (one bit each of a "
            f"label mask), this one has {len(propositions)}"
        )


__all__ = ["MAX_PROPOSITIONS", "check_propositions", "mask_of", "masks_of_indices", "symbols_of"]
