"""Navigation agents (PPO options) on unseen tasks: zero-shot tables, learning curves from a run's
snapshots (Figures 8 and 11), and what the planner's shield is worth.

Headline tables (evaluation seeds 1001-1003, which no tuning used; per-episode files beside
the table):

    .venv/bin/python benchmarks/nav_eval.py eval --checkpoint checkpoints/nav1-point.pt \\
        --out docs/results/nav1-point --tasks dnf recursive
    .venv/bin/python benchmarks/nav_eval.py eval --checkpoint checkpoints/pointltl2.pt \\
        --out docs/results/pointltl2 --tasks deepltl-zones

Learning curves (each snapshot of ``fdo train --snapshot-every N`` of every run given as
LABEL=RUN, and the rows of earlier ``curve.csv`` files given with ``--csv``; development seed
7), or of the evaluations a run made while training (``--evals LABEL=RUN/evals.csv``, its
``eval_seed``; pass that seed and ``eval_episodes`` for the axis label):

    .venv/bin/python benchmarks/nav_eval.py curve --runs fdo=RUN1 no-value=RUN2 \\
        --tasks dnf recursive --out docs/results/fig8

The shield against no mask (development seed 7), on tasks with something to avoid:

    .venv/bin/python benchmarks/nav_eval.py shield --checkpoint CKPT --tasks deepltl-zones

The shield's motion model against the worlds' own motion:

    .venv/bin/python benchmarks/nav_eval.py motion

``eval`` writes ``<task>-<seed>.json`` (``fdo eval --json`` files) and ``summary.md``
(``summary DIR`` writes it again from the files, e.g. of evaluations split over processes);
``curve`` writes ``curve.csv`` and ``curve.png``. Steps are those of successful episodes (as
the peers count them); optimality is the yardstick's lower bound over the steps taken (an
upper bound on the true optimality, since the bound ignores dynamics and avoidance).
"""

from __future__ import annotations

import argparse
import ast
import csv
import json
import math
import re
import time
from collections import Counter
from pathlib import Path

import numpy as np
import torch

from fdo.agents import load_agent
from fdo.evaluate.zero_shot import eval_settings, evaluate, resolve_world, write_records
from fdo.logic import DEEPLTL_ZONES
from fdo.nets.continuous import gaussian_entropy
from fdo.planner import PlannerConfig

ZONE_TASKS = {f"deepltl-zones-{i + 1}": "ltl:" + t for i, t in enumerate(DEEPLTL_ZONES)}
# DeepLTL's published success / mean steps on PointLtl2 (docs: ../shared/design/navigation.md).
PEERS = {
    "deepltl-zones-1": ("0.922 / 303", "0.852 / 452", "0.595 / 424"),
    "deepltl-zones-2": ("0.912 / 300", "0.847 / 451", "0.142 / 417"),
    "deepltl-zones-3": ("0.962 / 260", "0.892 / 450", "0.667 / 415"),
    "deepltl-zones-4": ("0.901 / 203", "0.872 / 303", "0.690 / 332"),
    "deepltl-zones-5": ("0.912 / 187", "0.851 / 291", "0.660 / 293"),
    "deepltl-zones-6": ("0.978 / 106", "0.894 / 137", "0.930 / 124"),
}


def expand(tasks: list[str]) -> dict[str, str]:
    """Task names to task text: ``deepltl-zones`` is DeepLTL's six, anything else is itself."""
    out: dict[str, str] = {}
    for t in tasks:
        if t == "deepltl-zones":
            out.update(ZONE_TASKS)
        else:
            out[re.sub(r"[^A-Za-z0-9_-]+", "_", t)[:40]] = t
    return out


def _ci(x) -> tuple[float, float]:
    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return (float(x.mean()) if len(x) else math.nan), math.nan
    return float(x.mean()), float(1.96 * x.std(ddof=1) / math.sqrt(len(x)))


def _planner(agent, sets: list[str]) -> PlannerConfig:
    given = {}
    for item in sets:
        key, _, value = item.partition("=")
        words = {"true": True, "false": False, "none": None}
        if value.lower() in words:
            given[key] = words[value.lower()]
        else:
            try:
                given[key] = ast.literal_eval(value)
            except (ValueError, SyntaxError):  # a bare word: a string setting (score=q)
                given[key] = value
    return PlannerConfig.for_agent(agent, **given)


def _row(name: str, text: str, pooled: list[dict], per_seed: list[float]) -> str:
    """One table row from the episode records (as dicts) of a task over its seeds."""
    won = [r for r in pooled if r["success"]]
    s, o = _ci([r["success"] for r in pooled]), _ci([r["optimality"] for r in pooled])
    n = Counter(r["outcome"] for r in pooled)
    peers = PEERS.get(name, ("", "", ""))
    task = text.removeprefix("ltl:").replace("|", "\\|")
    return (
        f"| `{task}` | {s[0]:.3f} ± {s[1]:.3f} | {_ci([r['steps'] for r in won])[0]:.0f} | "
        f"{_ci([r['optimal_steps'] for r in won])[0]:.0f} | {o[0]:.3f} ± {o[1]:.3f} | "
        + " / ".join(f"{x:.3f}" for x in per_seed)
        + f" | {n['success']} / {n['falsified']} / {n['timeout']} | "
        + " | ".join(peers)
        + " |"
    )


def _table(title: str, command: str, planner: str, rows: list[str]) -> list[str]:
    return [
        f"# {title}",
        "",
        f"Command: `{command}`; planner {planner}. Success and optimality: mean ± 95% CI "
        "over all episodes; steps: mean over successful episodes, beside the yardstick's lower "
        "bound for them. Outcomes: successes / falsified (an avoided zone entered or the "
        "boundary crossed) / time-outs.",
        "",
        "| task | success | steps | lower bound | optimality | per seed | outcomes | DeepLTL "
        "| GCRL-LTL | LTL2Action |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        *rows,
    ]


def cmd_summary(args) -> None:
    """summary.md again from a folder's ``<task>-<seed>.json`` files (e.g. of ``eval`` runs
    split over processes by seed or task and written into one folder)."""
    out = Path(args.dir)
    rows, planner, command = [], "", ""
    for name, text in expand(args.tasks).items():
        pooled, per_seed = [], []
        for seed in args.seeds:
            data = json.loads((out / f"{name}-{seed}.json").read_text())
            pooled += data["episodes"]
            per_seed.append(float(np.mean([r["success"] for r in data["episodes"]])))
            st = data["settings"]
            planner = json.dumps(st["planner"])
            command = (
                f"python benchmarks/nav_eval.py eval --checkpoint {st['checkpoint']} --tasks "
                f"{' '.join(args.tasks)} --seeds {' '.join(map(str, args.seeds))} --episodes "
                f"{st['episodes']}"
            )
        rows.append(_row(name, text, pooled, per_seed))
    lines = _table(f"`{out}`, joined", command, planner, rows)
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def cmd_eval(args) -> None:
    agent = load_agent(args.checkpoint)
    env = resolve_world(agent, args.env, str(args.checkpoint))
    planner = _planner(agent, args.set)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, text in expand(args.tasks).items():
        pooled, per_seed = [], []
        for seed in args.seeds:
            t0 = time.time()
            records = evaluate(agent, env, text, args.episodes, seed, planner=planner)
            settings = eval_settings(
                agent, args.checkpoint, env, text, args.episodes, seed, planner
            )
            path = out / f"{name}-{seed}.json"
            write_records(path, settings, records)
            pooled += json.loads(path.read_text())["episodes"]  # as `summary` reads them
            per_seed.append(float(np.mean([r.success for r in records])))
            print(f"{name} seed {seed}: success {per_seed[-1]:.3f} ({time.time() - t0:.0f} s)")
        rows.append(_row(name, text, pooled, per_seed))
    command = (
        f"python benchmarks/nav_eval.py eval --checkpoint {args.checkpoint} --tasks "
        f"{' '.join(args.tasks)} --seeds {' '.join(map(str, args.seeds))} --episodes "
        f"{args.episodes}"
    )
    lines = _table(f"`{args.checkpoint}` on {env}", command, planner.describe(), rows)
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def cmd_shield(args) -> None:
    agent = load_agent(args.checkpoint)
    env = resolve_world(agent, args.env, str(args.checkpoint))
    print("| task | planner | success | steps | successes / falsified / time-outs |")
    print("| --- | --- | --- | --- | --- |")
    for text in expand(args.tasks).values():
        for label, given in (("shield", {}), ("no mask", {"avoid_unsafe": False})):
            planner = PlannerConfig.for_agent(agent, **given)
            records = evaluate(agent, env, text, args.episodes, args.seed, planner=planner)
            n = Counter(r.outcome for r in records)
            won = [r.steps for r in records if r.success]
            steps = f"{np.mean(won):.0f}" if won else ""
            print(
                f"| `{text.removeprefix('ltl:')}` | {label} | "
                f"{np.mean([r.success for r in records]):.3f} | {steps} | "
                f"{n['success']} / {n['falsified']} / {n['timeout']} |",
                flush=True,
            )


def cmd_motion(args) -> None:
    """How far the shield's motion model is off: from 64 worlds after 20 random steps, hold a
    random action for ``--horizon`` steps, and compare the predicted body-frame displacement
    with the world's."""
    from fdo.envs import make_batch
    from fdo.planner.continuous import MotionModel

    print("| world | moved (median, m) | error (median, m) | error (90th pct, m) |")
    print("| --- | --- | --- | --- |")
    for env in args.envs:
        model, world = MotionModel.fit(env), make_batch(env, 64)
        rng = np.random.default_rng(args.seed)
        obs = world.reset(seed=args.seed)
        for _ in range(20):
            obs, _ = world.step(rng.uniform(-1, 1, (64, 2)))
        action = rng.uniform(-1, 1, (64, 2))
        pos, mat = (x.copy() for x in world.robot_frame())
        predicted = model.paths(model.state(obs), action, args.horizon)[:, -1]
        for _ in range(args.horizon):
            world.step(action)
        d = (world.robot_frame()[0] - pos)[:, :2]
        actual = np.einsum("bi,bij->bj", d, mat[:, :2, :2])  # into the starting body frame
        err = np.hypot(*(predicted - actual).T)
        print(
            f"| {env} | {np.median(np.hypot(*actual.T)):.3f} | {np.median(err):.3f} "
            f"| {np.percentile(err, 90):.3f} |"
        )


def point_controller(world, colour: int, done: np.ndarray) -> np.ndarray:
    """A privileged proportional controller for the Point (it reads the true zone and robot
    positions, which no agent sees): turn towards the nearest zone of ``colour`` and drive at
    it, forwards or backwards, whichever needs the smaller turn; slow while the turn is large."""
    pos, mat = world.robot_frame()
    yaw = np.arctan2(mat[:, 1, 0], mat[:, 0, 0])
    centres, colours = world.zones()
    d = np.where((colours == colour)[..., None], centres - pos[:, None, :2], np.inf)
    target = d[np.arange(len(d)), np.argmin(np.hypot(d[..., 0], d[..., 1]), axis=1)]
    error = (np.arctan2(target[:, 1], target[:, 0]) - yaw + np.pi) % (2 * np.pi) - np.pi
    back = np.abs(error) > np.pi / 2
    error = np.where(back, (error + 2 * np.pi) % (2 * np.pi) - np.pi, error)  # the rear's
    speed = np.where(np.abs(error) < 0.6, 1.0, 0.2) * np.where(back, -1.0, 1.0)
    actions = np.stack([speed, np.clip(3.0 * error, -1.0, 1.0)], axis=1)
    actions[done] = 0.0
    return actions


def cmd_reach(args) -> None:
    """How fast the agent's options reach one zone, against `point_controller` on the same
    episodes (development seed 7): steps over the yardstick's lower bound, so the bound's
    slack (dynamics it ignores) and the options' own are told apart. First, how tightly the
    Point itself turns at full speed (action (-1, 1) held, after 200 steps to settle)."""
    from fdo.envs import make_batch
    from fdo.evaluate.zero_shot import draw_episode, episode_seed, run_episodes, task_sampler

    agent = load_agent(args.checkpoint)
    env = resolve_world(agent, args.env, str(args.checkpoint))
    probe = make_batch(env, 1)
    if probe.robot.name != "point":
        raise SystemExit(f"reach: the controller drives a Point; {env} has another robot")
    probe.reset(seed=args.seed)
    xy, yaw = [], []
    for _ in range(400):
        probe.step(np.array([[-1.0, 1.0]]))
        pos, mat = probe.robot_frame()
        xy.append(pos[0, :2].copy())
        yaw.append(np.arctan2(mat[0, 1, 0], mat[0, 0, 0]))
    rate = abs(np.diff(np.unwrap(yaw[200:]))).mean() / probe.robot.dt
    speed = np.linalg.norm(np.diff(xy[200:], axis=0), axis=1).mean() / probe.robot.dt
    print(
        f"`{args.checkpoint}` on {env}, {args.episodes} episodes per colour, seed {args.seed}; "
        f"the Point at (-1, 1): {speed:.2f} m/s, yaw rate {rate:.2f} rad/s, turn radius "
        f"{speed / rate:.2f} m"
    )
    print("| subgoal | policy | success | steps (median) | steps / lower bound (median) |")
    print("| --- | --- | --- | --- | --- |")
    for colour, name in enumerate(probe.propositions):
        sample = task_sampler(name, agent.space.propositions, env)
        seeds = [episode_seed(args.seed, i) for i in range(args.episodes)]
        drawn = [draw_episode(env, s, sample) for s in seeds]
        layouts, bound = [d[0] for d in drawn], np.array([d[2] for d in drawn])
        agent_steps, agent_done, _ = run_episodes(
            agent, env, layouts, [d[1] for d in drawn], seeds=seeds
        )
        world = make_batch(env, args.episodes)
        world.reset(layouts=layouts)
        steps, done = np.zeros(args.episodes, dtype=np.int64), np.zeros(args.episodes, bool)
        for t in range(world.max_episode_steps):
            _, labels = world.step(point_controller(world, colour, done))
            hit = (labels == colour) & ~done
            steps[hit], done = t + 1, done | hit
            if done.all():
                break
        for label, st, ok in (
            ("the agent's option", agent_steps, agent_done),
            ("proportional controller", steps, done),
        ):
            print(
                f"| {name} | {label} | {ok.mean():.2f} | {np.median(st[ok]):.0f} | "
                f"{np.median(st[ok] / bound[ok]):.2f} |",
                flush=True,
            )


def cmd_probe(args) -> None:
    """Does each agent's option aim at its subgoal? `fdo.evaluate.probe.goal_probe` (one-zone
    episodes of the option alone, 64 layouts per colour, layout seed 1000 + colour)."""
    from fdo.evaluate.probe import goal_probe

    if args.controller:
        _controller_first(args.controller, args.worlds, args.seed)
    for path in args.checkpoints:
        agent = load_agent(path)
        env = resolve_world(agent, args.env, str(path))
        result = goal_probe(
            agent, env, worlds=args.worlds, seed=args.seed, stochastic=not args.mean
        )
        how = "the actor's mean" if args.mean else "sampled actions"
        print(f"`{path}` on {env}, {args.worlds} layouts per colour, seed {args.seed}, {how}")
        print(result.table(), flush=True)
        if args.out:
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            name = f"{Path(path).stem}{'.mean' if args.mean else ''}.probe.json"
            (out / name).write_text(json.dumps(result.to_dict()))


def _controller_first(env: str, worlds: int, seed: int) -> None:
    """The probe's "another colour first" for the go-to-zone controller (it drives straight
    at the nearest zone of its colour), on the probe's layouts: the yardstick for aiming."""
    from fdo.envs import make_batch, resolve_env_id
    from fdo.envs.nav import GoToZone
    from fdo.evaluate.probe import colour_world

    env = resolve_env_id(env)
    firsts, hits, ratios = [], [], []
    for c, name in enumerate(make_batch(env, 1).propositions):
        world = colour_world(env, worlds, seed, c)
        bound = np.array([world.step_lower_bound([[name]], b=b) or 0 for b in range(worlds)])
        ctrl, first = GoToZone(world, [name]), np.full(worlds, -1)
        steps = np.zeros(worlds, np.int64)
        for t in range(world.max_episode_steps):
            _, labels = world.step(ctrl())
            first = np.where((first < 0) & (labels >= 0), labels, first)
            steps[(steps == 0) & (labels == c)] = t + 1
            if ctrl.done.all():
                break
        firsts.append((first >= 0) & (first != c))
        hits.append(ctrl.done)
        ok = (steps > 0) & (bound > 0)
        ratios.append(steps[ok] / bound[ok])
    print(
        f"go-to-zone controller on {env}: another colour first "
        f"{np.mean(firsts):.1%}, reached {np.mean(hits):.2f}, "
        f"steps / bound (median) {np.median(np.concatenate(ratios)):.2f}"
    )


def cmd_actor(args) -> None:
    """The actor's Gaussian along a run: median |mean|, std and |mean| / std per action
    dimension over 64 worlds x 50 steps of the agent acting on sequences of two subgoals. With
    clipped actions what the world gets depends on |mean| / std where the Gaussian is wider
    than the box, so mean and std growing together is a drift that changes no behaviour."""
    from fdo.envs import make_batch

    print(
        "| checkpoint | median \\|mean\\| | median std | median \\|mean\\| / std | entropy (nats) |"
    )
    print("| --- | --- | --- | --- | --- |")
    for path in args.checkpoints:
        agent = load_agent(path)
        world = make_batch(resolve_world(agent, args.env, str(path)), 64)
        obs, rng = world.reset(seed=args.seed), np.random.default_rng(args.seed)
        seqs = torch.from_numpy(agent.space.sample(rng, 64, 2, agent.config.max_level + 1, 0.0))
        means, stds = [], []
        for _ in range(50):
            with torch.no_grad():
                mean, std = (t.numpy() for t in agent.distribution(agent.features(obs), seqs))
            means.append(mean)
            stds.append(std)
            obs, _ = world.step(agent.to_world(mean + std * rng.standard_normal(mean.shape)))
        m, sd = np.abs(np.concatenate(means)), np.concatenate(stds)
        entropy = float(gaussian_entropy(torch.from_numpy(sd)).mean())
        fmt = lambda x: " / ".join(f"{v:.2f}" for v in np.median(x, 0))  # noqa: E731
        print(f"| `{path}` | {fmt(m)} | {fmt(sd)} | {fmt(m / sd)} | {entropy:.2f} |", flush=True)


def _snapshots(run: Path) -> list[tuple[int, Path]]:
    return sorted(
        (int(re.search(r"agent-(\d+)\.pt$", p.name).group(1)), p)
        for p in (run / "snapshots").glob("agent-*.pt")
    )


def cmd_curve(args) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = expand(args.tasks)
    rows = []
    for path in args.csv:  # curves evaluated before (e.g. of a run stopped earlier), joined
        with open(path) as f:
            for r in csv.DictReader(f):
                rows.append(
                    {"run": r["run"], "env_steps": int(r["env_steps"])}
                    | {name: float(r[name]) for name in tasks}
                )
    for spec in args.evals:  # a run's own evaluations during training (evals.csv), as they are
        label, _, path = spec.partition("=")
        by_steps: dict[int, dict] = {}
        with open(path) as f:
            for r in csv.DictReader(f):
                if r["family"] in tasks:
                    steps = int(r["env_steps"])
                    by_steps.setdefault(steps, {"run": label, "env_steps": steps})
                    by_steps[steps][r["family"]] = float(r["success"])
        rows += [r for _, r in sorted(by_steps.items()) if all(n in r for n in tasks)]
    for spec in args.runs:
        label, _, run = spec.partition("=")
        for steps, path in _snapshots(Path(run)):
            if args.every and steps % args.every:
                continue
            agent = load_agent(path)
            env = resolve_world(agent, args.env, str(path))
            planner = PlannerConfig.for_agent(agent)
            row = {"run": label, "env_steps": steps}
            for name, text in tasks.items():
                records = evaluate(agent, env, text, args.episodes, args.seed, planner=planner)
                row[name] = round(float(np.mean([r.success for r in records])), 3)
            rows.append(row)
            print(row, flush=True)
    with open(out / "curve.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks), 3.6), squeeze=False)
    for ax, name in zip(axes[0], tasks):
        for label in dict.fromkeys(r["run"] for r in rows):
            mine = [r for r in rows if r["run"] == label]
            x = [r["env_steps"] / 1e6 for r in mine]
            ax.plot(x, [r[name] for r in mine], "o-", label=label)
        ax.axhline(0.95, color="grey", lw=0.8, ls="--")
        ax.set_title(name)
        ax.set_xlabel("env steps (M)")
        ax.set_ylim(0, 1.02)
    axes[0][0].set_ylabel(f"zero-shot success ({args.episodes} episodes, seed {args.seed})")
    axes[0][0].legend()
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("eval")
    e.add_argument("--checkpoint", required=True)
    e.add_argument("--env", default=None, help="default: the world it was trained on")
    e.add_argument("--out", required=True)
    e.add_argument("--tasks", nargs="+", default=["dnf", "recursive"])
    e.add_argument("--seeds", type=int, nargs="+", default=[1001, 1002, 1003])
    e.add_argument("--episodes", type=int, default=500)
    e.add_argument("--set", nargs="*", default=[], help="planner fields, e.g. stochastic=False")
    s = sub.add_parser("shield")
    s.add_argument("--checkpoint", required=True)
    s.add_argument("--env", default=None)
    s.add_argument("--tasks", nargs="+", default=["deepltl-zones"])
    s.add_argument("--seed", type=int, default=7)
    s.add_argument("--episodes", type=int, default=100)
    c = sub.add_parser("curve")
    c.add_argument("--runs", nargs="*", default=[], help="LABEL=RUN_DIR")
    c.add_argument("--csv", nargs="*", default=[], help="curve.csv files to draw beside")
    c.add_argument(
        "--evals", nargs="*", default=[], help="LABEL=evals.csv: a run's evaluations in training"
    )
    c.add_argument("--env", default=None)
    c.add_argument("--tasks", nargs="+", default=["dnf", "recursive"])
    c.add_argument("--out", required=True)
    c.add_argument("--seed", type=int, default=7)
    c.add_argument("--episodes", type=int, default=100)
    c.add_argument("--every", type=int, default=0, help="only snapshots at multiples of this")
    j = sub.add_parser("summary", help="summary.md from an eval folder's per-episode files")
    j.add_argument("dir")
    j.add_argument("--tasks", nargs="+", default=["dnf", "recursive"])
    j.add_argument("--seeds", type=int, nargs="+", default=[1001, 1002, 1003])
    m = sub.add_parser("motion")
    m.add_argument("--envs", nargs="+", default=["fdo/Nav1-Point-v0", "fdo/Nav1-Car-v0"])
    m.add_argument("--horizon", type=int, default=20)
    m.add_argument("--seed", type=int, default=5)
    r = sub.add_parser("reach", help="the options' speed to one zone against a controller")
    r.add_argument("--checkpoint", required=True)
    r.add_argument("--env", default=None)
    r.add_argument("--episodes", type=int, default=50)
    r.add_argument("--seed", type=int, default=7)
    pr = sub.add_parser("probe", help="does the option aim at its subgoal (fdo.evaluate.probe)")
    pr.add_argument("checkpoints", nargs="*")
    pr.add_argument("--env", default=None)
    pr.add_argument("--worlds", type=int, default=64)
    pr.add_argument("--seed", type=int, default=1000)
    pr.add_argument("--out", default=None, help="write <checkpoint>.probe.json here")
    pr.add_argument("--controller", default=None, help="ENV: the go-to-zone controller's figure")
    pr.add_argument("--mean", action="store_true", help="act with the actor's mean, not samples")
    a = sub.add_parser("actor", help="the actor's mean and std along a run's snapshots")
    a.add_argument("checkpoints", nargs="+")
    a.add_argument("--env", default=None)
    a.add_argument("--seed", type=int, default=3)
    args = ap.parse_args()
    commands = {
        "actor": cmd_actor,
        "probe": cmd_probe,
        "reach": cmd_reach,
        "eval": cmd_eval,
        "shield": cmd_shield,
        "curve": cmd_curve,
        "motion": cmd_motion,
        "summary": cmd_summary,
    }
    commands[args.cmd](args)


if __name__ == "__main__":
    main()
