"""The Navigation fast loop: judge a learning change in minutes before any long run.

Each arm trains level 1 only (one subgoal per episode) on Nav1-Point for 500k env steps, one
torch thread per run, runs side by side (``--jobs``, one per core); then the goal-sensitivity
probe (`fdo.evaluate.probe`: 64 layouts per colour, layout seed 1000 + colour) reads each
agent. An arm is a name and ``fdo train`` flags on the ``nav1-point`` preset (which has the goal
rings; ``--goal-planes 0`` gives A.9's nets):

    .venv/bin/python benchmarks/diagnostics/nav_fast_loop.py --out runs/fast \\
        --arm "a9=--goal-planes 0" --arm "rings=" --seeds 0 1 2

About 2.5 minutes per run on one core of the 2-core machine (500k steps, with the final
evaluation), so three seeds of two arms take about 8 minutes. Writes ``RUN/probe.json`` per
run and ``summary.md`` (one row per run, then each arm's mean) in ``--out``; runs already
probed are not trained again.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

FAST = [
    "--max-level", "1",
    "--total-steps", "500000",
    "--eval-every", "10000000",
    "--eval-tasks", "dnf",
    "--eval-episodes", "10",
    "--threads", "1",
]  # fmt: skip


def train_and_probe(out: Path, env: str, arm: str, flags: str, seed: int, worlds: int) -> dict:
    run = out / f"{arm}-s{seed}"
    probe_file = run / "probe.json"
    if probe_file.exists():
        return json.loads(probe_file.read_text())
    bin_dir = Path(sys.executable).parent
    env_vars = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cmd = [str(bin_dir / "fdo"), "train", "--env", env, "--seed", str(seed), "--out", str(run)]
    if (run / "checkpoint.pt").exists():
        cmd.append("--resume")
    subprocess.run(cmd + FAST + shlex.split(flags), check=True, env=env_vars,
                   stdout=subprocess.DEVNULL)  # fmt: skip
    code = (
        "import json, sys, torch; torch.set_num_threads(1)\n"
        "from fdo.agents import load_agent\n"
        "from fdo.envs import resolve_env_id\n"
        "from fdo.evaluate.probe import goal_probe\n"
        "a = load_agent(sys.argv[1])\n"
        "r = goal_probe(a, resolve_env_id(a.config.env), worlds=int(sys.argv[2]))\n"
        "open(sys.argv[3], 'w').write(json.dumps(r.to_dict()))\n"
    )
    subprocess.run(
        [sys.executable, "-c", code, str(run / "agent.pt"), str(worlds), str(probe_file)],
        check=True,
        env=env_vars,
    )
    return json.loads(probe_file.read_text())


def row(label: str, r: dict) -> str:
    shift = " / ".join(f"{v:.2f}" for v in r["actor_shift"])
    success = np.mean(list(r["success"].values()))
    return (
        f"| {label} | {success:.2f} | {r['other_first']:.0%} | {r['steps_over_bound']:.2f} "
        f"| {shift} | {r['critic_spread']:.2f} | {r['value_order_spread']:.2f} |"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--env", default="nav1-point")
    p.add_argument("--arm", action="append", required=True, help="NAME=FLAGS")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--worlds", type=int, default=64)
    args = p.parse_args()
    arms = dict(a.split("=", 1) for a in args.arm)
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [(arm, flags, s) for arm, flags in arms.items() for s in args.seeds]
    with ThreadPoolExecutor(args.jobs) as pool:
        results = list(
            pool.map(
                lambda j: train_and_probe(args.out, args.env, j[0], j[1], j[2], args.worlds), jobs
            )
        )
    lines = [
        f"Fast loop on {args.env}: level 1, 500k env steps, seeds {args.seeds}; the probe's "
        f"{args.worlds} layouts per colour (`{' '.join(sys.argv)}`).",
        "",
        "| run | reach success | another colour first | steps / bound | actor shift / std "
        "(per action dim) | V_g spread | V order spread |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (arm, flags, s), r in zip(jobs, results):
        lines.append(row(f"{arm} (`{flags}`) seed {s}", r))
    for arm in arms:
        rs = [r for (a, _, _), r in zip(jobs, results) if a == arm]
        mean = {
            "success": {"all": float(np.mean([np.mean(list(r["success"].values())) for r in rs]))},
            "other_first": float(np.mean([r["other_first"] for r in rs])),
            "steps_over_bound": float(np.nanmean([r["steps_over_bound"] for r in rs])),
            "actor_shift": list(np.mean([r["actor_shift"] for r in rs], axis=0)),
            "critic_spread": float(np.mean([r["critic_spread"] for r in rs])),
            "value_order_spread": float(np.nanmean([r["value_order_spread"] for r in rs])),
        }
        lines.append(row(f"**{arm}, mean of {len(rs)}**", mean))
    text = "\n".join(lines) + "\n"
    (args.out / "summary.md").write_text(text)
    print(text)


if __name__ == "__main__":
    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
