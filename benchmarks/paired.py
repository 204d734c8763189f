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

import argparse

import numpy as np

from fdo.evaluate.paired import METRICS, describe, paired_differences
from fdo.evaluate.zero_shot import load_records


def records(path: str) -> list[dict]:
    """The episode records of an ``fdo eval --json`` file, each with what the pairing reads."""
    episodes = load_records(path)[1]  # ValueError naming the file if it is not one
    keys = ("seed", "task", *METRICS)
    if not episodes:
        raise ValueError(f"{path}: no episode records")
    if not all(isinstance(r, dict) and all(k in r for k in keys) for r in episodes):
        raise ValueError(f"{path}: an episode record lacks one of {', '.join(keys)}")
    return episodes


def main(pairs: list[str]) -> None:
    pooled: dict[str, list[np.ndarray]] = {m: [] for m in METRICS}
    loaded = []  # every pair read and checked before anything is printed
    for pair in pairs:
        paths = pair.split(":")
        if len(paths) != 2 or not all(paths):
            raise ValueError(f"{pair!r}: give a pair of files as A.json:B.json")
        a, b = records(paths[0]), records(paths[1])
        try:
            loaded.append((pair, a, paired_differences(a, b)))
        except ValueError as err:
            raise ValueError(f"{pair}: {err}") from None
    for pair, a, diffs in loaded:
        for m, d in diffs.items():
            pooled[m].append(d)
        print(f"{pair} ({len(a)} episodes): {describe(diffs)}")
    all_ = {m: np.concatenate(ds) for m, ds in pooled.items()}
    print(f"all ({len(all_['success'])} episodes): {describe(all_)}")


if __name__ == "__main__":
    from _cli import run

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("pairs", nargs="+", metavar="A.json:B.json", help="evaluations of A and B")
    run(main, ap.parse_args().pairs)
