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

from fdo.evaluate.zero_shot import load_records, mean_ci


def load(path: str) -> list[dict]:
    return load_records(path)[1]


def main(pairs: list[str]) -> None:
    diffs: dict[str, list[np.ndarray]] = {"success": [], "return": [], "optimality": []}
    for pair in pairs:
        a_path, b_path = pair.split(":")
        a, b = load(a_path), load(b_path)
        if [(r["seed"], r["task"]) for r in a] != [(r["seed"], r["task"]) for r in b]:
            raise SystemExit(f"{pair}: not the same episodes")
        row = []
        for metric, store in diffs.items():
            d = np.array([float(x[metric]) - float(y[metric]) for x, y in zip(a, b)])
            store.append(d)
            m, h = mean_ci(d)
            row.append(f"{metric} {m:+.3f} ± {h:.3f}")
        print(f"{pair} ({len(a)} episodes): " + ", ".join(row))
    pooled = []
    for metric, store in diffs.items():
        m, h = mean_ci(np.concatenate(store))
        pooled.append(f"{metric} {m:+.3f} ± {h:.3f}")
    print(f"all ({sum(len(d) for d in diffs['success'])} episodes): " + ", ".join(pooled))


if __name__ == "__main__":
    main(sys.argv[1:])
