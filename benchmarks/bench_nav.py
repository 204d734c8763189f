"""Speed of the Navigation worlds: batched env-steps per second, observations included.

    python benchmarks/bench_nav.py [--seconds 3] [--threads 0]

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


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--threads", type=int, default=0)
    args = parser.parse_args()
    print(f"load average before: {load()}")
    print("| world | B | threads | env-steps/s | outside MuJoCo |\n| --- | --- | --- | --- | --- |")
    for env_id in ("fdo/Nav1-Point-v0", "fdo/Nav1-Car-v0"):
        for num_envs in (1, 16, 64):
            rate, share = measure(env_id, num_envs, args.seconds, args.threads)
            print(f"| {env_id} | {num_envs} | {args.threads} | {rate:,.0f} | {share:.0%} |")
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
