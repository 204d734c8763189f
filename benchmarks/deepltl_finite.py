"""DeepLTL's finite tasks beside the peers: its five LetterWorld tasks (and LTL2Action's
families), its five FlatWorld tasks.

Headline (three evaluation seeds no tuning used, per-episode files beside the table):

    .venv/bin/python benchmarks/deepltl_finite.py eval --checkpoint checkpoints/letterworld.pt \\
        --out docs/results/letterworld --seeds 1001 1002 1003 --episodes 500
    .venv/bin/python benchmarks/deepltl_finite.py eval --world flatworld \\
        --checkpoint checkpoints/flatworld.pt --out docs/results/flatworld --episodes 200

Learning curve of a run and its wall-clock to solution (each snapshot of ``fdo train
--snapshot-every N`` on the five tasks; development seed 7, 100 episodes per task):

    .venv/bin/python benchmarks/deepltl_finite.py curve --run RUN --out docs/results/letterworld

Automaton sizes and build times (the LetterWorld tasks, 500 draws of each family):

    .venv/bin/python benchmarks/deepltl_finite.py automata

``eval`` writes ``<task>-<seed>.json`` (``fdo eval --json`` files) and ``summary.md``; ``curve``
writes ``curve.csv``, ``curve.png`` and prints the first snapshot at which every task reaches
success 0.95 with the run's wall-clock seconds at that step (from its ``progress.csv``). In
FlatWorld "optimal steps" is a lower bound (`fdo.envs.flat.bound`), not the optimum.
"""

from __future__ import annotations

import argparse
import csv
import re
import time
from pathlib import Path

import numpy as np

from fdo.agents import load_agent
from fdo.evaluate.tables import run_table, summary_markdown
from fdo.evaluate.zero_shot import eval_settings, evaluate
from fdo.logic import DEEPLTL_FLAT, DEEPLTL_LETTER
from fdo.planner import PlannerConfig

WORLDS = {  # env, its tasks, the families run beside them, the peers' table (peers.json)
    "letterworld": (
        "fdo/LetterWorld-v0",
        {f"deepltl-{i + 1}": "ltl:" + t for i, t in enumerate(DEEPLTL_LETTER)},
        {name: name for name in ("ltl2action-eventually", "ltl2action-until")},
        "LetterWorld",
    ),
    "flatworld": (
        "fdo/FlatWorld-v0",
        {f"deepltl-flat-{i + 1}": "ltl:" + t for i, t in enumerate(DEEPLTL_FLAT)},
        {},
        "FlatWorld",
    ),
}
ENV, TASKS, FAMILIES, _ = WORLDS["letterworld"]


def cmd_eval(args) -> None:
    """The table of `fdo.evaluate.tables` (what ``fdo eval --seeds ... --out`` writes) for the
    world's five tasks and its families, with the peers beside."""
    env, tasks, families, title = WORLDS[args.world]
    agent = load_agent(args.checkpoint)
    planner = PlannerConfig.for_agent(agent)
    rows = run_table(
        lambda text, seed: evaluate(agent, env, text, args.episodes, seed, planner=planner),
        lambda text, seed: eval_settings(
            agent, args.checkpoint, env, text, args.episodes, seed, planner
        ),
        {**tasks, **families},
        args.seeds,
        Path(args.out),
        report=lambda line: print(line, flush=True),
    )
    command = (
        f"python benchmarks/deepltl_finite.py eval --world {args.world} --checkpoint "
        f"{args.checkpoint} --seeds {' '.join(map(str, args.seeds))} --episodes {args.episodes}; "
        f"planner {planner.to_dict()}"
    )
    exact = args.world == "letterworld"
    text = summary_markdown(f"{title} LTL tasks: `{args.checkpoint}`", command, rows, exact)
    (Path(args.out) / "summary.md").write_text(text)
    print(text)


def _wall_clock(run: Path) -> list[tuple[int, float]]:
    with open(run / "progress.csv") as f:
        return [(int(r["env_steps"]), float(r["seconds"])) for r in csv.DictReader(f)]


def cmd_curve(args) -> None:
    env, tasks, _, title = WORLDS[args.world]
    run, out = Path(args.run), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    clock = _wall_clock(run)
    snaps = sorted(
        (int(re.search(r"agent-(\d+)\.pt$", p.name).group(1)), p)
        for p in (run / "snapshots").glob("agent-*.pt")
    )
    rows = []
    for steps, path in snaps:
        agent = load_agent(path)
        planner = PlannerConfig.for_agent(agent)
        seconds = np.interp(steps, [c[0] for c in clock], [c[1] for c in clock])
        row = {"env_steps": steps, "seconds": round(float(seconds), 1)}
        for name, text in tasks.items():
            records = evaluate(agent, env, text, args.episodes, args.seed, planner=planner)
            row[name] = round(float(np.mean([r.success for r in records])), 3)
            won = [r.steps for r in records if r.success]
            row[name + "-steps"] = round(float(np.mean(won)), 1) if won else ""
        rows.append(row)
        print(row, flush=True)
    with open(out / "curve.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    solved = next((r for r in rows if all(r[n] >= 0.95 for n in tasks)), None)
    if solved:
        print(
            f"every task >= 0.95 first at {solved['env_steps']:,} env steps, "
            f"{solved['seconds']:.0f} s ({solved['seconds'] / 60:.1f} min) of training"
        )
    else:
        print("no snapshot reaches success 0.95 on every task")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    x = [r["env_steps"] / 1e6 for r in rows]
    for i, (name, text) in enumerate(tasks.items()):
        ax.plot(x, [r[name] for r in rows], marker="o", label=f"{i + 1}: {text[4:]}")
    ax.axhline(0.95, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("env steps (M)")
    ax.set_ylabel(f"success ({args.episodes} episodes, seed {args.seed})")
    ax.set_title(f"FDO on {title}, DeepLTL's five tasks (zero-shot)")
    ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=120)


def cmd_automata(args) -> None:
    """Automaton size and build time: the five tasks, and ``--n`` draws of each family."""
    from fdo.logic import clear_caches, family_sampler, parse_task
    from fdo.logic.ltl.automaton import _build

    props = tuple("abcdefghijkl")

    def timed(make):
        clear_caches()
        _build.cache_clear()
        t0 = time.perf_counter()
        task = make()
        built = time.perf_counter() - t0
        t0 = time.perf_counter()
        n = len(task.sequences())
        return task.automaton.n_states, built, n, time.perf_counter() - t0

    print("| task | states | build (ms) | subgoal sequences | their enumeration (ms) |")
    print("| --- | --- | --- | --- | --- |")
    for name, text in TASKS.items():
        states, built, n, enum = timed(lambda text=text: parse_task(text, props))
        print(f"| {name} | {states} | {built * 1e3:.1f} | {n} | {enum * 1e3:.1f} |")

    def spread(values, scale: float, fmt: str) -> str:
        return " / ".join(format(v * scale, fmt) for v in np.percentile(values, [50, 95, 100]))

    for family in FAMILIES:
        rng, draw = np.random.default_rng(args.seed), family_sampler(family)
        rows = np.array([timed(lambda d=draw, r=rng: d(r, props)) for _ in range(args.n)])
        print(
            f"| {family} ({args.n} draws; median / p95 / max) | {spread(rows[:, 0], 1, '.0f')} "
            f"| {spread(rows[:, 1], 1e3, '.1f')} | {spread(rows[:, 2], 1, '.0f')} "
            f"| {spread(rows[:, 3], 1e3, '.1f')} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("eval")
    e.add_argument("--world", choices=sorted(WORLDS), default="letterworld")
    e.add_argument("--checkpoint", default="checkpoints/letterworld.pt")
    e.add_argument("--out", default="docs/results/letterworld")
    e.add_argument("--seeds", type=int, nargs="+", default=[1001, 1002, 1003])
    e.add_argument("--episodes", type=int, default=500)
    c = sub.add_parser("curve")
    c.add_argument("--world", choices=sorted(WORLDS), default="letterworld")
    c.add_argument("--run", required=True)
    c.add_argument("--out", default="docs/results/letterworld")
    c.add_argument("--seed", type=int, default=7)
    c.add_argument("--episodes", type=int, default=100)
    a = sub.add_parser("automata")
    a.add_argument("--n", type=int, default=500)
    a.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    {"eval": cmd_eval, "curve": cmd_curve, "automata": cmd_automata}[args.cmd](args)


if __name__ == "__main__":
    from _cli import run

    run(main)
