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
import shlex
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import torch
from _peers import peer_cells

from fdo.agents import PPOAgent, load_agent
from fdo.envs import resolve_env_id
from fdo.evaluate.zero_shot import (
    eval_settings,
    evaluate,
    load_records,
    propositions_of,
    resolve_world,
    task_sampler,
    write_records,
)
from fdo.logic import DEEPLTL_ZONES
from fdo.nets.continuous import gaussian_entropy
from fdo.planner import PlannerConfig

ZONE_TASKS = {f"deepltl-zones-{i + 1}": "ltl:" + t for i, t in enumerate(DEEPLTL_ZONES)}
PEERS = peer_cells("pointltl2")  # DeepLTL, GCRL-LTL, LTL2Action: success / steps (peers.json)


RECORD_KEYS = ("success", "optimality", "outcome", "steps", "optimal_steps")
"""What the tables read of an episode record."""


def expand(tasks: list[str]) -> dict[str, str]:
    """Task names to task text: ``deepltl-zones`` is DeepLTL's six, anything else is itself
    (named by its text, cut to a file name). Two tasks that would share a name are refused."""
    out: dict[str, str] = {}
    for t in tasks:
        named = ZONE_TASKS if t == "deepltl-zones" else {re.sub(r"[^A-Za-z0-9_-]+", "_", t)[:40]: t}
        for name, text in named.items():
            if out.setdefault(name, text) != text:
                raise ValueError(
                    f"--tasks {out[name]!r} and {text!r} would both be written as {name}-SEED.json"
                )
    return out


# ------------------------------------------------------------------ checks of the arguments
def _at_least(minimum: int, **values) -> None:
    """Refuse a count or seed (or any of a list of them) below ``minimum``, naming its flag."""
    for name, value in values.items():
        flag = "--" + name.replace("_", "-")
        for v in value if isinstance(value, list) else [value]:
            if v < minimum:
                raise ValueError(f"{flag} must be at least {minimum}, got {v}")
        if isinstance(value, list) and len(set(value)) < len(value):
            raise ValueError(f"{flag} repeats a value: {' '.join(map(str, value))}")


def _tasks(tasks: list[str], agent, env: str) -> dict[str, str]:
    """`expand`, every task checked against the agent's propositions in ``env`` now, before
    the first episode (a formula that does not parse, a symbol the world lacks, a bad family)."""
    named = expand(tasks)
    for text in named.values():
        try:
            task_sampler(text, propositions_of(agent), env)
        except ValueError as err:
            raise ValueError(f"--tasks {text!r}: {err}") from None
    return named


def _option_agent(path: str, command: str):
    """The PPO option agent in ``path``; a grid agent or a formula baseline is refused."""
    agent = load_agent(path)
    if not isinstance(agent, PPOAgent):
        why = (
            f"the {agent.config.method} baseline, which has no options"
            if agent.config.on_policy
            else f"an agent of the grid world {agent.config.env}"
        )
        raise ValueError(
            f"{command} needs a PPO option agent of a Navigation world; {path} is {why}"
        )
    return agent


def _nav_world(env: str, flag: str) -> str:
    """The registered id of the Navigation (continuous) world ``env``; a grid world is refused."""
    from fdo.envs.registry import ROBOT_SPECS

    env_id = resolve_env_id(env)
    if env_id not in ROBOT_SPECS:
        raise ValueError(f"{flag} {env}: {env_id} is a grid world, not a Navigation world")
    return env_id


def _out_dir(path: str, flag: str = "--out") -> Path:
    """The output folder, made now (``OSError`` if it cannot be)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {path}: exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _check_out(path: str | None, flag: str = "--out") -> None:
    """Refuse an output folder that is a file, before any work (`_out_dir` makes it later)."""
    if path is not None and Path(path).exists() and not Path(path).is_dir():
        raise ValueError(f"{flag} {path}: exists and is not a directory")


def _labelled(spec: str, flag: str, what: str) -> tuple[str, str]:
    label, sep, value = spec.partition("=")
    if not sep or not label or not value:
        raise ValueError(f"{flag} {spec!r}: give LABEL={what}")
    return label, value


def _read_csv(path: str, flag: str, types: dict) -> list[dict]:
    """A CSV file's rows, the columns of ``types`` converted; ``ValueError`` naming the file."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = sorted(set(types) - set(reader.fieldnames or ()))
        if missing:
            raise ValueError(f"{flag} {path}: no column {', '.join(missing)}")
        try:
            return [r | {k: tp(r[k]) for k, tp in types.items()} for r in reader]
        except (TypeError, ValueError) as err:
            raise ValueError(f"{flag} {path}, line {reader.line_num}: {err}") from None


def _command() -> str:
    """This run's command line, as typed (every flag: --set, --env, ...)."""
    return shlex.join(["python", *sys.argv])


def _ci(x) -> tuple[float, float]:
    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return (float(x.mean()) if len(x) else math.nan), math.nan
    return float(x.mean()), float(1.96 * x.std(ddof=1) / math.sqrt(len(x)))


def _sets(sets: list[str]) -> dict:
    """``--set KEY=VALUE ...`` as planner fields (checked by `_planner`)."""
    given = {}
    for item in sets:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--set {item!r}: give KEY=VALUE, e.g. stochastic=False")
        words = {"true": True, "false": False, "none": None}
        if value.lower() in words:
            given[key] = words[value.lower()]
        else:
            try:
                given[key] = ast.literal_eval(value)
            except (ValueError, SyntaxError):  # a bare word: a string setting (score=q)
                given[key] = value
    return given


def _planner(agent, given: dict) -> PlannerConfig:
    try:
        return PlannerConfig.for_agent(agent, **given)
    except (TypeError, ValueError) as err:
        raise ValueError(f"--set: {err}") from None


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
    split over processes by seed or task and written into one folder). The files must be of
    one evaluation: the same checkpoint, world, planner and episodes per seed."""
    _at_least(0, seeds=args.seeds)
    out = Path(args.dir)
    if not out.is_dir():
        raise ValueError(f"{args.dir}: no such directory")
    tasks = expand(args.tasks)
    paths = {(name, seed): out / f"{name}-{seed}.json" for name in tasks for seed in args.seeds}
    missing = [p.name for p in paths.values() if not p.is_file()]
    if missing:
        raise ValueError(f"{out} has no {', '.join(missing)} (written by eval)")
    episodes, first = {}, None
    for key, path in paths.items():
        settings, records = load_records(path)
        if settings is None:
            raise ValueError(f"{path}: no settings (an older file), so its planner is unknown")
        if not records or not all(isinstance(r, dict) and set(RECORD_KEYS) <= set(r)
                                  for r in records):  # fmt: skip
            raise ValueError(f"{path}: an episode record lacks one of {', '.join(RECORD_KEYS)}")
        shared = {k: settings.get(k) for k in ("checkpoint", "env", "planner", "episodes")}
        if first is None:
            first = (path, shared)
        elif shared != first[1]:
            differ = ", ".join(k for k in shared if shared[k] != first[1][k])
            raise ValueError(f"{path} and {first[0]} differ in {differ}: not one evaluation")
        episodes[key] = records
    rows = []
    for name, text in tasks.items():
        pooled, per_seed = [], []
        for seed in args.seeds:
            pooled += episodes[name, seed]
            per_seed.append(float(np.mean([r["success"] for r in episodes[name, seed]])))
        rows.append(_row(name, text, pooled, per_seed))
    st = first[1]
    title = f"`{st['checkpoint']}` on {st['env']}, {st['episodes']} episodes per seed, joined"
    lines = _table(title, _command(), json.dumps(st["planner"]), rows)
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def cmd_eval(args) -> None:
    _at_least(1, episodes=args.episodes)
    _at_least(0, seeds=args.seeds)
    _check_out(args.out)
    given = _sets(args.set)
    agent = load_agent(args.checkpoint)
    env = resolve_world(agent, args.env, str(args.checkpoint))
    planner = _planner(agent, given)
    tasks = _tasks(args.tasks, agent, env)
    out = _out_dir(args.out)
    rows = []
    for name, text in tasks.items():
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
    lines = _table(f"`{args.checkpoint}` on {env}", _command(), planner.describe(), rows)
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def cmd_shield(args) -> None:
    _at_least(1, episodes=args.episodes)
    _at_least(0, seed=args.seed)
    agent = load_agent(args.checkpoint)
    if agent.config.is_formula:
        raise ValueError(
            f"shield compares the planner with and without its mask; {args.checkpoint} is the "
            f"{agent.config.method} baseline, which has no planner"
        )
    env = resolve_world(agent, args.env, str(args.checkpoint))
    tasks = _tasks(args.tasks, agent, env)
    print("| task | planner | success | steps | successes / falsified / time-outs |")
    print("| --- | --- | --- | --- | --- |")
    for text in tasks.values():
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

    _at_least(1, horizon=args.horizon)
    _at_least(0, seed=args.seed)
    envs = [_nav_world(env, "--envs") for env in args.envs]
    print("| world | moved (median, m) | error (median, m) | error (90th pct, m) |")
    print("| --- | --- | --- | --- |")
    for env in envs:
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
    from fdo.evaluate.zero_shot import draw_episode, episode_seed, run_episodes

    _at_least(1, episodes=args.episodes)
    _at_least(0, seed=args.seed)
    agent = _option_agent(args.checkpoint, "reach")
    env = resolve_world(agent, args.env, str(args.checkpoint))
    probe = make_batch(env, 1)
    if probe.robot.name != "point":
        raise ValueError(
            f"reach: the controller drives a Point; {env} has the {probe.robot.name} robot"
        )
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

    if not args.checkpoints and not args.controller:
        raise ValueError("probe: give checkpoints to probe, or --controller ENV, or both")
    _at_least(1, worlds=args.worlds)
    _at_least(0, seed=args.seed)
    _check_out(args.out)
    controller = _nav_world(args.controller, "--controller") if args.controller else None
    agents = []  # every checkpoint checked before the first probe
    for path in args.checkpoints:
        agent = _option_agent(path, "probe")
        agents.append((path, agent, resolve_world(agent, args.env, str(path))))
    if controller:
        _controller_first(controller, args.worlds, args.seed)
    for path, agent, env in agents:
        result = goal_probe(
            agent, env, worlds=args.worlds, seed=args.seed, stochastic=not args.mean
        )
        how = "the actor's mean" if args.mean else "sampled actions"
        print(f"`{path}` on {env}, {args.worlds} layouts per colour, seed {args.seed}, {how}")
        print(result.table(), flush=True)
        if args.out:
            out = _out_dir(args.out)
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

    _at_least(0, seed=args.seed)
    agents = []  # every checkpoint checked before the first is measured
    for path in args.checkpoints:
        agent = _option_agent(path, "actor")
        agents.append((path, agent, resolve_world(agent, args.env, str(path))))
    print(
        "| checkpoint | median \\|mean\\| | median std | median \\|mean\\| / std | entropy (nats) |"
    )
    print("| --- | --- | --- | --- | --- |")
    for path, agent, env in agents:
        world = make_batch(env, 64)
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
    found = ((re.fullmatch(r"agent-(\d+)\.pt", p.name), p) for p in (run / "snapshots").glob("*"))
    return sorted((int(m.group(1)), p) for m, p in found if m)


def cmd_curve(args) -> None:
    _at_least(1, episodes=args.episodes)
    _at_least(0, seed=args.seed, every=args.every)
    _check_out(args.out)
    tasks = expand(args.tasks)
    rows = []
    for path in args.csv:  # curves evaluated before (e.g. of a run stopped earlier), joined
        types = {"run": str, "env_steps": int} | {name: float for name in tasks}
        rows += [{k: r[k] for k in types} for r in _read_csv(path, "--csv", types)]
    for spec in args.evals:  # a run's own evaluations during training (evals.csv), as they are
        label, path = _labelled(spec, "--evals", "evals.csv")
        by_steps: dict[int, dict] = {}
        for r in _read_csv(path, "--evals", {"family": str, "env_steps": int, "success": float}):
            if r["family"] in tasks:
                by_steps.setdefault(r["env_steps"], {"run": label, "env_steps": r["env_steps"]})
                by_steps[r["env_steps"]][r["family"]] = r["success"]
        found = [r for _, r in sorted(by_steps.items()) if all(n in r for n in tasks)]
        if not found:
            raise ValueError(f"--evals {path}: no evaluation of all of {', '.join(tasks)}")
        rows += found
    runs = []  # every run checked before the first snapshot is evaluated
    for spec in args.runs:
        label, run = _labelled(spec, "--runs", "RUN_DIR")
        if not Path(run).is_dir():
            raise ValueError(f"--runs {spec}: {run} is no directory")
        snaps = [(n, p) for n, p in _snapshots(Path(run)) if not args.every or n % args.every == 0]
        if not snaps:
            at = f" at a multiple of --every {args.every}" if args.every else ""
            raise ValueError(
                f"--runs {spec}: no snapshots/agent-<N>.pt{at} in {run} "
                "(a run keeps them with fdo train --snapshot-every N)"
            )
        first = load_agent(snaps[0][1])
        _tasks(args.tasks, first, resolve_world(first, args.env, str(snaps[0][1])))
        runs.append((label, snaps))
    if not rows and not runs:
        raise ValueError("curve: nothing to draw; give --runs, --evals or --csv")
    out = _out_dir(args.out)
    for label, snaps in runs:
        for steps, path in snaps:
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
    from _cli import run

    run(main)
