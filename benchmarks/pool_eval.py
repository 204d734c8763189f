"""Headline numbers of a shipped agent on a pool of fresh evaluation seeds.

    for s in 1001 1002 1003; do for t in dnf recursive; do
      fdo eval --checkpoint checkpoints/room.pt --tasks $t --episodes 500 --seed $s \
        --json docs/results/pool3/room-$t-$s.json
    done; done
    .venv/bin/python benchmarks/pool_eval.py docs/results/pool3/room-{dnf,recursive}-*.json \
        --targets 0.95,0.90

Seeds 1001-1003 are the pool that no tuning used (tuning and development used seeds 0, 1, 3,
99, 777 and 12345). Prints, per task family, each seed's success and optimality with a 95%
interval over its episodes, the pooled figure over all episodes, and the Student-t interval
over the seeds' means; with ``--targets S,O`` how far the pooled figure is from each target.
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from fdo.evaluate.zero_shot import load_records
from fdo.viz.curves import mean_ci_over_seeds


def _ci(x: np.ndarray) -> tuple[float, float]:
    return float(x.mean()), float(1.96 * x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="+", help="fdo eval --json files named <x>-<family>-<seed>")
    ap.add_argument("--targets", default=None, help="success,optimality targets, e.g. 0.95,0.90")
    args = ap.parse_args()
    families: dict[str, list] = defaultdict(list)
    for f in args.files:
        m = re.search(r"-(dnf|recursive|long:\d+)-(\d+)\.json$", Path(f).name)
        if not m:
            raise ValueError(f"{f}: name it <agent>-<family>-<seed>.json")
        families[m.group(1)].append((int(m.group(2)), load_records(f)[1]))
    targets = [float(t) for t in args.targets.split(",")] if args.targets else None
    print("| tasks | eval seed | episodes | success | optimality |")
    print("| --- | --- | --- | --- | --- |")
    for family, runs in families.items():
        pooled = {"success": [], "optimality": []}
        means = {"success": [], "optimality": []}
        for seed, records in sorted(runs):
            row = []
            for metric in ("success", "optimality"):
                x = np.array([float(r[metric]) for r in records])
                pooled[metric].append(x)
                means[metric].append(x.mean())
                row.append("{:.3f} ± {:.3f}".format(*_ci(x)))
            print(f"| {family} | {seed} | {len(records)} | {row[0]} | {row[1]} |")
        cells = []
        for metric in ("success", "optimality"):
            m, ci = _ci(np.concatenate(pooled[metric]))
            over_seeds = mean_ci_over_seeds(np.array(means[metric]))
            cells.append(f"{m:.3f} ± {ci:.3f} (over seeds: {over_seeds})")
        n = sum(len(r) for _, r in runs)
        seeds = ",".join(str(s) for s, _ in sorted(runs))
        print(f"| {family} | pool {seeds} | {n} | {cells[0]} | {cells[1]} |")
        if targets:
            for metric, target in zip(("success", "optimality"), targets):
                m = float(np.concatenate(pooled[metric]).mean())
                verdict = "met" if m >= target else f"short by {target - m:.3f}"
                print(f"|  | target {metric} {target:.2f} | | {verdict} | |")


if __name__ == "__main__":
    from _cli import run

    run(main)
