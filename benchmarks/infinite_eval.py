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
import time
from pathlib import Path

from fdo.agents import load_agent
from fdo.envs import ExactWorld, make_batch, single_label
from fdo.evaluate.tables import run_table, summary_markdown
from fdo.evaluate.zero_shot import eval_settings, evaluate, resolve_world
from fdo.logic import TASK_SETS, parse_task
from fdo.planner import PlannerConfig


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
    clock = {"s": 0.0, "steps": 0}

    def evaluate_one(text: str, seed: int):
        t = time.perf_counter()
        rs = evaluate(agent, env_id, text, args.episodes, seed, args.batch, planner)
        clock["s"] += time.perf_counter() - t
        clock["steps"] += sum(r.steps for r in rs)
        return rs

    tasks = {f"{args.tasks}-{k}": text for k, text in enumerate(TASK_SETS[args.tasks], 1)}
    rows = run_table(
        evaluate_one,
        lambda text, seed: eval_settings(
            agent, args.checkpoint, env_id, text, args.episodes, seed, planner
        ),
        tasks,
        args.seeds,
        args.out,
        report=lambda line: print(line, flush=True),
    )
    per_step = clock["s"] / max(clock["steps"], 1)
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
    command = (
        f"python benchmarks/infinite_eval.py --checkpoint {args.checkpoint} --tasks {args.tasks} "
        f"--seeds {' '.join(map(str, args.seeds))} --episodes {args.episodes}; planner defaults "
        "(Algorithm 2 on lassos)"
    )
    text = summary_markdown(f"`{args.checkpoint}` on {env_id}: {args.tasks}", command, rows, exact)
    text += (
        f"Translation (parse and Spot, per task, mean): {translate_ms:.1f} ms. Planner and world: "
        f"{1e3 * per_step:.3f} ms per env step.{finite_line}\n"
    )
    (args.out / "summary.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
