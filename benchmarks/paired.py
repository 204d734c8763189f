"""Paired comparison of two methods on the same evaluation episodes (``fdo eval --json``).

    .venv/bin/python benchmarks/paired.py A1.json:B1.json [A2.json:B2.json ...]

Each pair holds the per-episode records of method A and method B on the same episodes (same
evaluation seed, hence the same layouts and tasks, checked); files of either shape are read,
``{"settings": ..., "episodes": [...]}`` or (written before settings were recorded) a bare list.
Prints, per metric, the mean of A - B over all episodes of all pairs with a 95% confidence
half-width (normal approximation, ``fdo.evaluate.zero_shot.mean_ci`` as in ``fdo eval``), and
the same per pair (one per seed).
"""

from __future__ import annotations

import sys

import numpy as np

from fdo.evaluate.paired import METRICS, describe, paired_differences
from fdo.evaluate.zero_shot import load_records


def main(pairs: list[str]) -> None:
    pooled: dict[str, list[np.ndarray]] = {m: [] for m in METRICS}
    for pair in pairs:
        a_path, b_path = pair.split(":")
        a, b = load_records(a_path)[1], load_records(b_path)[1]
        try:
            diffs = paired_differences(a, b)
        except ValueError as err:
            raise SystemExit(f"{pair}: {err}") from None
        for m, d in diffs.items():
            pooled[m].append(d)
        print(f"{pair} ({len(a)} episodes): {describe(diffs)}")
    all_ = {m: np.concatenate(ds) for m, ds in pooled.items()}
    print(f"all ({len(all_['success'])} episodes): {describe(all_)}")


if __name__ == "__main__":
    main(sys.argv[1:])
