"""Timing of the worlds: batched env-steps per second (observations included) and the oracle.

    python benchmarks/speed/bench_envs.py [--seconds 2]

Steps: random actions, ``B`` in {1, 64, 1024}, each for about ``--seconds`` seconds after a
warm-up; one env-step is one env of the batch moving once, so a batch step counts ``B``.
Oracle: the median time of `optimal_steps` on random layouts with random DNF tasks
(`fdo.logic.sample_dnf`, its defaults: 3-5 terms of 1-5 literals), limit = the episode limit,
with the progression memo tables emptied before each task.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from fdo.envs import make_batch, optimal_steps
from fdo.logic import clear_caches, sample_dnf


def steps_per_second(env_id: str, num_envs: int, seconds: float) -> float:
    world = make_batch(env_id, num_envs)
    world.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 4, size=(256, num_envs))
    for a in actions[:16]:
        world.step(a)
    done, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            world.step(a)
        done += len(actions)
    return done * num_envs / (time.perf_counter() - start)


def oracle_median(env_id: str, tasks: int) -> tuple[float, float]:
    """Median seconds per task, and the fraction of tasks solvable within the limit."""
    world = make_batch(env_id, 1)
    rng = np.random.default_rng(0)
    times, solved = [], 0
    for i in range(tasks):
        world.reset(seed=i)
        task = sample_dnf(rng, world.propositions)
        clear_caches()
        t = time.perf_counter()
        result = optimal_steps(world.tabular(0), task, world.max_episode_steps)
        times.append(time.perf_counter() - t)
        solved += result.solved
    return statistics.median(times), solved / tasks


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--tasks", type=int, default=200)
    args = parser.parse_args()
    print("| world | B | env-steps/s |\n| --- | --- | --- |")
    for env_id in ("fdo/Letter-v0", "fdo/Room-v0"):
        for num_envs in (1, 64, 1024):
            rate = steps_per_second(env_id, num_envs, args.seconds)
            print(f"| {env_id} | {num_envs} | {rate:,.0f} |")
    print("\n| world | oracle median per task | solved within limit |\n| --- | --- | --- |")
    for env_id in ("fdo/Letter-v0", "fdo/Room-v0"):
        median, solved = oracle_median(env_id, args.tasks)
        print(f"| {env_id} | {median * 1e3:.2f} ms | {solved:.0%} |")


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
