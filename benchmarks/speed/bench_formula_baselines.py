"""The formula baselines' encoders (speed) and how their greedy policies fail (loops).

    .venv/bin/python benchmarks/speed/bench_formula_baselines.py encoders
    .venv/bin/python benchmarks/speed/bench_formula_baselines.py epsilon --checkpoint A \
        --env letter10 --tasks long:4 --epsilons 0,0.05,0.2

``encoders``: forward + backward time of the R-GCN (GCN-LTL) and the GRU (GRU-LTL) on 512
sampled tasks (half DNF, half Recursive, or ``long:D`` with ``--family``), one thread.

``epsilon``: evaluates a GCN-LTL / GRU-LTL checkpoint through ``fdo.evaluate.evaluate`` with its
greedy action replaced by a uniformly random one with probability epsilon. A greedy policy on a
deterministic world that stops making progress repeats itself until the time limit; if a little
randomness turns such timeouts into successes, the failures are loops, not falsified tasks.
"""

from __future__ import annotations

import argparse
import collections
import time

import numpy as np
import torch

from fdo.agents import load_agent
from fdo.agents.formula.agent import FormulaPolicy
from fdo.evaluate import summarize, zero_shot
from fdo.logic.ttl.sampling import sample_dnf, sample_long_horizon, sample_recursive
from fdo.nets.formula import GRUFormulaEncoder, RGCNFormulaEncoder


def encoders(family: str, batch: int, repeats: int) -> None:
    props = tuple("abcdefghijkl")
    rng = np.random.default_rng(0)
    if family.startswith("long:"):
        depth = int(family.split(":")[1])
        tasks = [sample_long_horizon(rng, props[:8], depth) for _ in range(batch)]
    else:
        tasks = [(sample_dnf if i % 2 else sample_recursive)(rng, props) for i in range(batch)]
    for enc in (RGCNFormulaEncoder(props), GRUFormulaEncoder(props)):
        inputs = enc.batch(tasks)
        for _ in range(2):
            enc.encode(*inputs).sum().backward()
        t = time.perf_counter()
        for _ in range(repeats):
            enc.encode(*inputs).sum().backward()
        ms = (time.perf_counter() - t) / repeats * 1e3
        print(f"{type(enc).__name__}: {ms:.1f} ms forward + backward for {batch} {family} tasks")


class EpsilonFormulaPolicy(FormulaPolicy):
    def __init__(self, agent, epsilon: float, rng: np.random.Generator):
        super().__init__(agent)
        self.epsilon, self.rng = epsilon, rng

    def act(self, obs: np.ndarray) -> np.ndarray:
        actions = super().act(obs)
        explore = self.rng.random(len(actions)) < self.epsilon
        actions[explore] = self.rng.integers(0, self.agent.n_actions, explore.sum())
        return actions


def epsilon(checkpoint: str, env: str, tasks: str, epsilons: str, episodes: int, seed: int):
    agent = load_agent(checkpoint)
    for eps in map(float, epsilons.split(",")):
        rng = np.random.default_rng(seed)
        zero_shot.make_policy = lambda a, planner=None, eps=eps, rng=rng: EpsilonFormulaPolicy(
            a, eps, rng
        )
        records = zero_shot.evaluate(agent, env, tasks, episodes=episodes, seed=seed)
        s = summarize(records)
        outcomes = dict(collections.Counter(r.outcome for r in records))
        print(f"epsilon {eps}: {tasks} success {s.success[0]:.2f} over {episodes} ({outcomes})")


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=("encoders", "epsilon"))
    p.add_argument("--family", default="dnf+recursive", help="encoders: or long:D")
    p.add_argument("--batch", type=int, default=512)
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--checkpoint")
    p.add_argument("--env", default="letter")
    p.add_argument("--tasks", default="dnf")
    p.add_argument("--epsilons", default="0,0.05,0.2")
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    if a.what == "encoders":
        encoders(a.family, a.batch, a.repeats)
    else:
        epsilon(a.checkpoint, a.env, a.tasks, a.epsilons, a.episodes, a.seed)


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
