"""A grid's final agents on many evaluation episodes: one Markdown table over seeds.

    for run in runs/fig5/letter/*/seed*; do for t in dnf recursive; do
      fdo eval --checkpoint $run/agent.pt --tasks $t --episodes 500 --seed 1 \
        --json $run/final-$t.json
    done; done
    .venv/bin/python benchmarks/final_table.py runs/fig5

Reads ``RUN_DIR/<world>/<method>/seed<k>/final-<tasks>.json`` (``fdo eval --json`` files, with
or without their settings) and prints per world, task family and method the mean over seeds of
each seed's success, return and optimality, with the half-width of a 95% Student-t interval over
seeds, and the episodes per seed.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import numpy as np

from fdo.evaluate.zero_shot import load_records
from fdo.viz.curves import mean_ci_over_seeds

METRICS = ("success", "return", "optimality")


def main(run_dir: str) -> None:
    if not Path(run_dir).is_dir():
        raise ValueError(f"{run_dir}: no such directory")
    paths = sorted(Path(run_dir).glob("*/*/seed*/final-*.json"))
    if not paths:
        raise ValueError(f"no <world>/<method>/seed<k>/final-<tasks>.json under {run_dir}")
    cells: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    for path in paths:
        world, method = path.parts[-4], path.parts[-3]
        family = path.stem.removeprefix("final-")
        records = load_records(path)[1]  # ValueError naming the file if it is not one
        if not records:
            raise ValueError(f"{path}: no episode records")
        if not all(isinstance(r, dict) and all(m in r for m in METRICS) for r in records):
            raise ValueError(f"{path}: an episode record lacks one of {', '.join(METRICS)}")
        cells[(world, family, method)].append(
            {m: np.mean([float(r[m]) for r in records]) for m in METRICS}
            | {"episodes": len(records)}
        )
    print("| world | tasks | method | seeds | episodes per seed | success | return | optimality |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for (world, family, method), seeds in sorted(cells.items()):
        row = [world, family, method, str(len(seeds)), str(seeds[0]["episodes"])]
        for metric in METRICS:
            row.append(mean_ci_over_seeds(np.array([s[metric] for s in seeds])))
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    from _cli import run

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", help="a grid of runs with their final-<tasks>.json files")
    run(main, ap.parse_args().run_dir)
