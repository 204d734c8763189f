"""Speed of the Navigation worlds: batched env-steps per second, observations included.

    python benchmarks/speed/bench_nav.py [--seconds 3] [--threads 0]
    python benchmarks/speed/bench_nav.py --units

``--units`` instead checks the robots against Safety Gym's published behaviour: the speed (from
the displacement of one env step) at full forward control and the turn rate (gyro z) at full
turning control, from rest on an empty plane, after 50 to 300 steps, and the robots' masses.
``--top-speed`` measures the Car's largest speed over one env step under bang-bang controls
(32 runs of 3000 steps, each switching at random every 1 to 34 steps), the figure behind
``fdo.envs.nav.robots.CAR.top_speed``.

Random actions on ``fdo/Nav1-Point-v0`` and ``fdo/Nav1-Car-v0`` (3 colours, 6 zones), ``B`` in
{1, 16, 64}, each for about ``--seconds`` seconds after a warm-up; one env-step is one env of
the batch moving once (10 physics steps), so a batch step counts ``B``. ``--threads`` is the
world's ``nthread`` (MuJoCo rollout threads; 0 = the calling thread). The share of the step
spent outside MuJoCo (lidar, sensors, labels) is timed on its own. The machine's load average
(``/proc/loadavg``) is printed before and after, since other jobs change the figures.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from fdo.envs import make_batch
from fdo.envs.nav import BatchedNavWorld, NavLayout


def load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def measure(env_id: str, num_envs: int, seconds: float, threads: int) -> tuple[float, float]:
    """(env-steps per second, fraction of a step spent outside MuJoCo)."""
    world = make_batch(env_id, num_envs, nthread=threads)
    world.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(64, num_envs, 2))
    for a in actions[:8]:
        world.step(a)
    done, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            world.step(a)
        done += len(actions)
    rate = done * num_envs / (time.perf_counter() - start)
    t = time.perf_counter()
    for _ in range(len(actions)):
        world._refresh()
    observe = (time.perf_counter() - t) / len(actions)
    world.close()
    return rate, observe * rate / num_envs


def units() -> None:
    far = NavLayout.make([(40.0, 40.0)], [0], 0.25, (0.0, 0.0), 0.0)
    print("| robot | step | speed, m/s | turn rate, rad/s |\n| --- | --- | --- | --- |")
    for robot, drive, spin, gyro_z in (("point", (1, 0), (0, 1), 5), ("car", (1, 1), (1, -1), 17)):
        world = BatchedNavWorld(2, robot=robot, walls=None)
        world.reset(layouts=[far, far])
        for t in range(1, 301):
            before = world.robot_xy()
            obs, _ = world.step(np.array([drive, spin], dtype=np.float64))
            if t in (50, 100, 200, 300):
                speed = np.hypot(*(world.robot_xy()[0] - before[0])) / world.robot.dt
                print(f"| {robot} {drive} / {spin} | {t} | {speed:.3f} | {obs[1, gyro_z]:.3f} |")
        print(f"mass of the {robot}: {world.model.body_subtreemass[1]:.6f} kg")


def car_top_speed() -> None:
    num_envs = 32
    world = BatchedNavWorld(num_envs, robot="car", walls=None)
    world.reset(layouts=[NavLayout.make([(40.0, 40.0)], [0], 0.25, (0.0, 0.0), 0.0)] * num_envs)
    rng = np.random.default_rng(1)
    period = np.repeat([1, 2, 3, 5, 8, 13, 21, 34], 4)
    actions = np.sign(rng.uniform(-1, 1, (num_envs, 2)))
    best = np.zeros(num_envs)
    for t in range(3000):
        switch = t % period == 0
        actions[switch] = np.sign(rng.uniform(-1, 1, (int(switch.sum()), 2)))
        before = world.robot_xy()
        world.step(actions)
        step = np.hypot(*(world.robot_xy() - before).T) / world.robot.dt
        best = np.maximum(best, step)
    print(f"the Car's largest speed over one env step: {best.max():.3f} m/s")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--units", action="store_true")
    parser.add_argument("--top-speed", action="store_true")
    args = parser.parse_args()
    if args.units:
        units()
        return
    if args.top_speed:
        car_top_speed()
        return
    print(f"load average before: {load()}")
    print("| world | B | threads | env-steps/s | outside MuJoCo |\n| --- | --- | --- | --- | --- |")
    for env_id in ("fdo/Nav1-Point-v0", "fdo/Nav1-Car-v0"):
        for num_envs in (1, 16, 64):
            rate, share = measure(env_id, num_envs, args.seconds, args.threads)
            print(f"| {env_id} | {num_envs} | {args.threads} | {rate:,.0f} | {share:.0%} |")
    print(f"load average after: {load()}")


if __name__ == "__main__":
    import sys

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
