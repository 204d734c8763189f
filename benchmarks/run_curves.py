"""The shipped runs' own evaluations as curves, one panel per world (`fdo.viz.curves.plot_runs`,
what ``fdo plot`` draws for a grid of runs).

    .venv/bin/python benchmarks/run_curves.py docs/results/nav-rings

Reads every ``ENV-evals.csv`` in the folder (the ``evals.csv`` a run writes: 50 episodes per
family at seed 12345) as one seed of FDO on ENV, and writes ``success.png``, ``optimality.png``,
``return.png`` (and SVGs) and ``results.md`` beside them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fdo.viz.curves import plot_runs
from fdo.viz.evals import read_evals


def main(folder: Path) -> None:
    if not folder.is_dir():
        raise ValueError(f"{folder}: no such directory")
    runs = {
        (f.name.removesuffix("-evals.csv"), "fdo"): {0: read_evals(f)}
        for f in sorted(folder.glob("*-evals.csv"))
    }
    if not runs:
        raise ValueError(f"no *-evals.csv in {folder}")
    for path in plot_runs(runs, folder, run_dir=str(folder)):
        print(f"wrote {path}")


if __name__ == "__main__":
    from _cli import run

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", type=Path, help="a folder of ENV-evals.csv files")
    run(main, ap.parse_args().folder)
