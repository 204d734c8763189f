"""Paired differences of two methods on the same evaluation episodes.

Two runs evaluated on the same seeds see the same layouts and tasks, so their difference is
measured episode by episode (the layout's luck cancels) rather than mean against mean.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fdo.evaluate.zero_shot import mean_ci

METRICS = ("success", "return", "optimality")


def paired_differences(
    a: Sequence[dict], b: Sequence[dict], metrics: Sequence[str] = METRICS
) -> dict[str, np.ndarray]:
    """Per metric, A - B episode by episode over records of ``fdo eval --json``. ``ValueError``
    unless both hold the same episodes (evaluation seed and task, in the same order)."""
    if [(r["seed"], r["task"]) for r in a] != [(r["seed"], r["task"]) for r in b]:
        raise ValueError(f"not the same episodes ({len(a)} and {len(b)} records)")
    return {m: np.array([float(x[m]) - float(y[m]) for x, y in zip(a, b)]) for m in metrics}


def describe(diffs: dict[str, np.ndarray]) -> str:
    """``metric mean ± 95% half-width`` per metric, comma-separated."""
    parts = []
    for metric, d in diffs.items():
        mean, half = mean_ci(d)
        parts.append(f"{metric} {mean:+.3f} ± {half:.3f}")
    return ", ".join(parts)
