"""What the Navigation agents' parts do, measured one at a time: the shield's motion model
against the worlds' own motion, the options' speed to one zone against a privileged controller,
whether each option aims at its subgoal, and the actor's Gaussian along a run.

    python benchmarks/diagnostics/nav_probes.py motion
    python benchmarks/diagnostics/nav_probes.py reach --checkpoint checkpoints/pointltl2.pt
    python benchmarks/diagnostics/nav_probes.py probe CHECKPOINT... --out docs/results/nav-probe
    python benchmarks/diagnostics/nav_probes.py probe --controller nav1-point
    python benchmarks/diagnostics/nav_probes.py actor RUN/snapshots/agent-*.pt

Tables and curves of the agents on tasks are ``fdo eval --seeds ... --out`` and ``fdo
experiment curve``; what the shield is worth, ``fdo eval`` beside ``fdo eval
--no-avoid-unsafe``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

from fdo.agents import PPOAgent, load_agent
from fdo.envs import resolve_env_id
from fdo.evaluate.zero_shot import resolve_world, task_sampler
from fdo.nets.continuous import gaussian_entropy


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("motion", help="the shield's motion model against the worlds' motion")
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
    commands = {"actor": cmd_actor, "probe": cmd_probe, "reach": cmd_reach, "motion": cmd_motion}
    commands[args.cmd](args)


if __name__ == "__main__":
    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
