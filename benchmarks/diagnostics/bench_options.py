"""How often each greedy option takes a shortest-path step towards its letter, by distance.

    .venv/bin/python benchmarks/diagnostics/bench_options.py --checkpoint checkpoints/letter.pt

For random layouts of the checkpoint's world, every letter g and random reachable states at
distance 1..D from g (breadth-first search over the world's own transition table, keys held
included), the option of g with no future (``Q_g(s, .; empty)``) acts greedily; the step is
right if it lowers the distance. A critic that ranks sequences well but cannot steer shows here
first (an exact one scores 1.00 at every distance).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from fdo.agents import load_agent
from fdo.envs import make_batch, resolve_env_id
from fdo.envs.grid.core import reachable


def distances_to(next_state: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Steps from every state to the nearest goal state (a large number if none)."""
    d = np.where(goal, 0, 1 << 30)
    while True:
        nd = np.where(goal, 0, np.minimum(d, d[next_state].min(1) + 1))
        if np.array_equal(nd, d):
            return d
        d = nd


@torch.no_grad()
def greedy_accuracy(agent, env_id: str, layouts: int, per_letter: int, max_d: int, seed: int):
    world = make_batch(env_id, 1)
    rng = np.random.default_rng(seed)
    right, total = np.zeros(max_d + 1), np.zeros(max_d + 1)
    enter, other = [], []  # next to g: max Q of the actions that enter g / of the rest
    space = agent.space
    for _ in range(layouts):
        world.reset(seed=int(rng.integers(1 << 30)))
        model = world.tabular(0)
        nxt = model.next_state
        seen = reachable(nxt, model.start)
        for g in range(space.k):
            d = distances_to(nxt, model.label == g)
            states = np.flatnonzero((d >= 1) & (d <= max_d) & seen)
            states = states[rng.permutation(len(states))[:per_letter]]
            if len(states) == 0:
                continue
            seq = np.full((len(states), 2), space.pad)
            seq[:, 0] = g
            with torch.no_grad():
                q = agent.q_values(model.observe(states), seq).float().numpy()
            best = q.argmax(1)
            ok = d[nxt[states, best]] == d[states] - 1
            near = d[states] == 1
            enters = d[nxt[states[near]]] == 0
            enter.append(np.where(enters, q[near], -np.inf).max(1))
            other.append(np.where(~enters, q[near], -np.inf).max(1))
            np.add.at(right, d[states], ok)
            np.add.at(total, d[states], 1)
    return right, total, np.concatenate(enter), np.concatenate(other)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--checkpoint", type=Path, required=True)
    p.add_argument("--layouts", type=int, default=40)
    p.add_argument("--per-letter", type=int, default=20, help="states per letter and layout")
    p.add_argument("--max-distance", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    agent = load_agent(a.checkpoint)
    env_id = resolve_env_id(agent.config.env)
    right, total, enter, other = greedy_accuracy(
        agent, env_id, a.layouts, a.per_letter, a.max_distance, a.seed
    )
    print(
        f"{a.checkpoint} ({agent.config.method} on {env_id}): greedy step is a shortest-path step"
    )
    for k in range(1, a.max_distance + 1):
        if total[k]:
            print(f"  distance {k}: {right[k] / total[k]:.2f} of {int(total[k])} states")
    print(f"  all: {right.sum() / max(1, total.sum()):.3f}")
    # Exact values next to g (R_F = 1, step cost c = 0.01, gamma = 0.99): entering g returns
    # R_F - c = 0.99, any other step at most -c + gamma * 0.99 = 0.97: a critic error of 0.02
    # already flips the greedy step.
    print(
        f"  next to g: max Q of entering {enter.mean():.3f} (exact 0.99), of any other action "
        f"{other.mean():.3f} (exact <= 0.97); other above entering in {np.mean(other > enter):.1%}"
    )


if __name__ == "__main__":
    import sys

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
