"""Tasks that never end beside the peers: DeepLTL's infinite-horizon tasks, scored by accepting
visits within the world's horizon (LetterWorld 75 steps, PointLtl2 1,000, FlatWorld 500).

    .venv/bin/python benchmarks/infinite_eval.py --checkpoint checkpoints/letterworld.pt \\
        --tasks deepltl-letter-infinite --seeds 1001 1002 1003 --episodes 100 \\
        --out docs/results/letterworld-infinite
    .venv/bin/python benchmarks/infinite_eval.py --checkpoint checkpoints/pointltl2.pt \\
        --tasks deepltl-zones-infinite --seeds 1001 1002 1003 --episodes 50 \\
        --out docs/results/pointltl2-infinite
    .venv/bin/python benchmarks/infinite_eval.py --checkpoint checkpoints/flatworld.pt \\
        --tasks deepltl-flat-infinite --seeds 1001 1002 1003 --episodes 50 \\
        --out docs/results/flatworld-infinite

Writes ``<set>-<k>-<seed>.json`` (``fdo eval --json`` files: every episode's visits, its exact
maximum on the grids, its outcome) and ``summary.md``: per task the accepting visits (mean ±
95% CI over all episodes, and per seed), the violation rate, on the grids the exact maximum and
visits / maximum, the planner's seconds per env step, and the peers' published numbers
(peers.json: DeepLTL and GCRL-LTL, mean ± s.d. over their seeds). ``--finite SET`` also times a
finite task set on the same world, for the per-step cost ratio.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from _peers import peer_cells

from fdo.agents import load_agent
from fdo.envs import ExactWorld, make_batch, single_label
from fdo.evaluate.zero_shot import eval_settings, evaluate, resolve_world, write_records
from fdo.logic import TASK_SETS, parse_task
from fdo.planner import PlannerConfig

PEERS = peer_cells("infinite")  # DeepLTL, GCRL-LTL: accepting visits, mean ± s.d. (peers.json)


def ci(x: np.ndarray) -> tuple[float, float]:
    half = 1.96 * x.std(ddof=1) / math.sqrt(len(x)) if len(x) > 1 else float("nan")
    return float(x.mean()), float(half)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--tasks", default="deepltl-letter-infinite", choices=sorted(TASK_SETS))
    ap.add_argument("--seeds", type=int, nargs="+", default=[1001, 1002, 1003])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--batch", type=int, default=50)
    ap.add_argument("--finite", default=None, help="a finite task set to time beside it")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    agent = load_agent(args.checkpoint)
    env_id = resolve_world(agent)
    exact = isinstance(make_batch(env_id, 1), ExactWorld)
    planner = PlannerConfig()
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    for text in TASK_SETS[args.tasks]:
        parse_task(text, agent.space.propositions, single_event=single_label(env_id))
    translate_ms = 1000 * (time.perf_counter() - t0) / len(TASK_SETS[args.tasks])
    rows = []
    total_s = total_steps = 0.0
    for k, text in enumerate(TASK_SETS[args.tasks], 1):
        per_seed, records = [], []
        for seed in args.seeds:
            t = time.perf_counter()
            rs = evaluate(agent, env_id, text, args.episodes, seed, args.batch, planner)
            total_s += time.perf_counter() - t
            total_steps += sum(r.steps for r in rs)
            settings = eval_settings(agent, args.checkpoint, env_id, text, args.episodes, seed,
                                     planner)  # fmt: skip
            write_records(args.out / f"{args.tasks}-{k}-{seed}.json", settings, rs)
            per_seed.append(np.mean([r.visits for r in rs]))
            records += rs
            print(f"{text} seed {seed}: visits {per_seed[-1]:.2f}", flush=True)
        visits = np.array([r.visits for r in records], dtype=float)
        violated = np.array([not r.success for r in records], dtype=float)
        row = {
            "task": text.removeprefix("ltl:"),
            "visits": ci(visits),
            "per_seed": per_seed,
            "violation": violated.mean(),
        }
        if exact:
            row["max"] = float(np.mean([r.max_visits for r in records]))
            row["ratio"] = ci(np.array([r.optimality for r in records]))
        rows.append(row)
    per_step = total_s / max(total_steps, 1)
    finite_line = ""
    if args.finite:
        t, steps = time.perf_counter(), 0
        for text in TASK_SETS[args.finite]:
            rs = evaluate(agent, env_id, text, args.episodes, args.seeds[0], args.batch, planner)
            steps += sum(r.steps for r in rs)
        finite = (time.perf_counter() - t) / max(steps, 1)
        finite_line = (
            f" The finite set `{args.finite}` on the same world (seed {args.seeds[0]}, "
            f"{args.episodes} episodes per task): {1e3 * finite:.3f} ms per env step, so the "
            f"infinite tasks cost {per_step / finite:.2f}x per step."
        )
    cols = ["task", "accepting visits", "per seed", "violation rate"]
    cols += ["exact maximum", "visits / maximum"] if exact else []
    cols += ["DeepLTL", "GCRL-LTL"]
    lines = [
        f"# `{args.checkpoint}` on {env_id}: {args.tasks}",
        "",
        f"Command: `python benchmarks/infinite_eval.py --checkpoint {args.checkpoint} --tasks "
        f"{args.tasks} --seeds {' '.join(map(str, args.seeds))} --episodes {args.episodes}`; "
        "planner defaults (Algorithm 2 on lassos). Accepting visits: mean ± 95% CI over all "
        f"{args.episodes * len(args.seeds)} episodes of a task; violation rate: episodes that "
        "made the task unsatisfiable (or left a bounded world) before the horizon. The peers: "
        "mean ± s.d. over their seeds (DeepLTL's paper, Table 1).",
        "",
        "| " + " | ".join(cols) + " |",
        "| " + " | ".join("---" for _ in cols) + " |",
    ]
    for r in rows:
        peers = PEERS.get(r["task"], ("–", "–"))
        per_seed = " / ".join(f"{v:.2f}" for v in r["per_seed"])
        task = r["task"].replace("|", "\\|")
        cells = [f"`{task}`", f"{r['visits'][0]:.2f} ± {r['visits'][1]:.2f}", per_seed,
                 f"{r['violation']:.3f}"]  # fmt: skip
        if exact:
            cells += [f"{r['max']:.2f}", f"{r['ratio'][0]:.3f} ± {r['ratio'][1]:.3f}"]
        cells += list(peers)
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Translation (parse and Spot, per task, mean): {translate_ms:.1f} ms. Planner and world: "
        f"{1e3 * per_step:.3f} ms per env step.{finite_line}",
    ]
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
