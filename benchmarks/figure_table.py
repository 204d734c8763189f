"""The Figure 8 / 11 table: final agents of several methods and seeds on the evaluation seeds,
each against a reference method paired over the same episodes.

    .venv/bin/python benchmarks/figure_table.py docs/results/fig8-rings/nav2-point \\
        --methods fdo novalue --budget 5M --world Nav2-Point

Reads ``DIR/METHOD-sS/FAMILY-SEED.json`` (per-episode files of ``nav_eval.py eval``, 100
episodes per evaluation seed), prints one markdown row per family: each method's success /
bound-over-steps per training seed, then for every method after the first the first minus it,
paired episode by episode (training seed S with S) and pooled, with a 95% half-width
(``fdo.evaluate.zero_shot.mean_ci``). Optimality counts a failed episode as 0, as ``fdo eval``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fdo.evaluate.paired import paired_differences
from fdo.evaluate.zero_shot import load_records, mean_ci

FAMILY_NAMES = {"dnf": "DNF", "recursive": "Recursive"}


def records(folder: Path, family: str, seeds: list[int]) -> list[dict]:
    out = []
    for s in seeds:
        out += load_records(str(folder / f"{family}-{s}.json"))[1]
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dir", type=Path)
    p.add_argument("--methods", nargs="+", default=["fdo", "novalue"])
    p.add_argument("--train-seeds", type=int, nargs="+", default=[0, 1])
    p.add_argument("--families", nargs="+", default=["dnf", "recursive"])
    p.add_argument("--seeds", type=int, nargs="+", default=[1001, 1002, 1003])
    p.add_argument("--world", default="")
    p.add_argument("--budget", default="")
    a = p.parse_args()
    head = ["world", "budget", "tasks"] + [f"{m} seeds {', '.join(map(str, a.train_seeds))}"
                                           for m in a.methods]  # fmt: skip
    head += [f"{a.methods[0]} - {m} (success / bound-over-steps)" for m in a.methods[1:]]
    print("| " + " | ".join(head) + " |")
    print("|" + " --- |" * len(head))
    for fam in a.families:
        runs = {
            m: {s: records(a.dir / f"{m}-s{s}", fam, a.seeds) for s in a.train_seeds
                if (a.dir / f"{m}-s{s}").is_dir()}
            for m in a.methods
        }  # fmt: skip
        cells = []
        for m in a.methods:
            per = [
                f"{np.mean([r['success'] for r in rs]):.3f} / "
                f"{np.mean([r['optimality'] for r in rs]):.3f}"
                for rs in runs[m].values()
            ]
            cells.append(", ".join(per) or "-")
        ref = runs[a.methods[0]]
        for m in a.methods[1:]:
            shared = [s for s in a.train_seeds if s in ref and s in runs[m]]
            if not shared:
                cells.append("-")
                continue
            diff: dict[str, list[np.ndarray]] = {"success": [], "optimality": []}
            for s in shared:
                try:
                    d = paired_differences(ref[s], runs[m][s], tuple(diff))
                except ValueError as err:
                    raise ValueError(f"{m} seed {s}, {fam}: {err}") from None
                for k in diff:
                    diff[k].append(d[k])
            cis = [mean_ci(np.concatenate(d)) for d in diff.values()]
            cells.append(" / ".join(f"{m:+.3f} ± {h:.3f}" for m, h in cis))
        print(
            f"| {a.world} | {a.budget} | {FAMILY_NAMES.get(fam, fam)} | " + " | ".join(cells) + " |"
        )


if __name__ == "__main__":
    from _cli import run

    run(main)
