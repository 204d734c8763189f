"""The shipped runs' own evaluations as curves: success and bound-over-steps against env steps.

    .venv/bin/python benchmarks/run_curves.py docs/results/nav-rings

Reads every ``RUN-evals.csv`` in the folder (the ``evals.csv`` a run writes: one row per
evaluation and task family, 50 episodes at seed 12345), writes ``curve.csv`` (run, env_steps,
then success per family) and ``curve.png`` (success above, bound over steps below, one line per
run, the 95% half-width as a band).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path: Path) -> dict[str, list[dict]]:
    by_family: dict[str, list[dict]] = {}
    with path.open() as f:
        for row in csv.DictReader(f):
            by_family.setdefault(row["family"], []).append(row)
    return by_family


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dir", type=Path)
    a = p.parse_args()
    runs = {f.name[: -len("-evals.csv")]: read(f) for f in sorted(a.dir.glob("*-evals.csv"))}
    if not runs:
        raise SystemExit(f"no *-evals.csv in {a.dir}")
    families = sorted({fam for r in runs.values() for fam in r})
    with (a.dir / "curve.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "env_steps", *families])
        for name, r in runs.items():
            steps = sorted({int(x["env_steps"]) for rows in r.values() for x in rows})
            for s in steps:
                cells = []
                for fam in families:
                    hit = [x for x in r.get(fam, []) if int(x["env_steps"]) == s]
                    cells.append(hit[0]["success"] if hit else "")
                w.writerow([name, s, *cells])
    fig, axes = plt.subplots(2, len(families), figsize=(5 * len(families), 6.5), squeeze=False)
    for j, fam in enumerate(families):
        for name, r in runs.items():
            rows = r.get(fam, [])
            x = [int(v["env_steps"]) / 1e6 for v in rows]
            for i, (key, ci) in enumerate((("success", "success_ci"),
                                           ("optimality", "optimality_ci"))):  # fmt: skip
                y = [float(v[key]) for v in rows]
                h = [float(v[ci]) for v in rows]
                (line,) = axes[i, j].plot(x, y, marker="o", label=name)
                lo = [m - e for m, e in zip(y, h)]
                hi = [m + e for m, e in zip(y, h)]
                axes[i, j].fill_between(x, lo, hi, alpha=0.15, color=line.get_color())
        axes[0, j].set_title(f"{fam}: success")
        axes[1, j].set_title(f"{fam}: bound / steps (0 for a failure)")
        for i in range(2):
            axes[i, j].set_xlabel("env steps (M)")
            axes[i, j].grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.dir / "curve.png", dpi=110)
    print(f"wrote {a.dir / 'curve.csv'} and {a.dir / 'curve.png'}")


if __name__ == "__main__":
    main()
