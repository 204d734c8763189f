"""How far V(s; xi) and the option critic's greedy value are from the exact optimal return.

    .venv/bin/python benchmarks/diagnostics/bench_values.py --checkpoint runs/.../checkpoint.pt \\
        [--length 2]

For random layouts of the checkpoint's world, random reachable states s and random sequences xi
of ``--length`` distinct letters, compares three numbers: the exact optimal return of "xi[0] ;
xi[1] ; ..." from s (breadth-first search, fdo.envs.grid.oracle; -c a step and R_F at the last
subgoal, discounted), V(s; xi) (FDO's multi-step value, if the agent has one) and
max_a Q_{xi[0]}(s, a; xi[1:]) (the option critic's greedy value, which eq. 4 builds on V at the
subgoal). Prints the mean error (value - exact) with its standard error and the rank correlation
with the exact return. Tells whether V lags the critic (the ``v_q_floor`` question).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
import torch

from fdo.agents import load_agent
from fdo.envs import make_batch, resolve_env_id
from fdo.envs.grid.core import reachable
from fdo.envs.grid.oracle import optimal_steps, sequence_return


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    ra, rb = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    return float(np.corrcoef(ra, rb)[0, 1])


@torch.no_grad()
def measure(agent, env_id: str, layouts: int, per_layout: int, length: int, seed: int):
    c = agent.config
    world = make_batch(env_id, 1)
    rng = np.random.default_rng(seed)
    space = agent.space
    exact, v, q = [], [], []
    for _ in range(layouts):
        world.reset(seed=int(rng.integers(1 << 30)))
        model = world.tabular(0)
        states = np.flatnonzero(reachable(model.next_state, model.start) & (model.label < 0))
        for s in rng.choice(states, size=min(per_layout, len(states)), replace=False):
            letters = rng.choice(space.k, size=length, replace=False)
            text = " ; ".join(model.propositions[i] for i in letters)
            res = optimal_steps(dataclasses.replace(model, start=int(s)), text, 400)
            if not res.solved:
                continue
            exact.append(float(sequence_return(res.steps, c.gamma, c.step_cost, c.reward_final)))
            seq = np.full((1, length + 1), space.pad)
            seq[0, :length] = letters
            obs = model.observe([s])
            q.append(float(agent.q_values(obs, seq).max(1).values[0]))
            if agent.v is not None:
                v.append(float(agent.sequence_value(obs, seq)[0]))  # V(s; xi)
    return np.array(exact), np.array(v), np.array(q)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--env", default=None, help="world (default: the checkpoint's)")
    p.add_argument("--layouts", type=int, default=20)
    p.add_argument("--per-layout", type=int, default=20)
    p.add_argument("--length", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    torch.set_num_threads(1)
    agent = load_agent(a.checkpoint)
    env_id = resolve_env_id(a.env or agent.config.env)
    exact, v, q = measure(agent, env_id, a.layouts, a.per_layout, a.length, a.seed)
    print(
        f"{a.checkpoint}: {len(exact)} (state, sequence of {a.length}) pairs, exact mean "
        f"{exact.mean():.3f}"
    )
    for name, x in (("V(s; xi)", v), ("max_a Q_xi0(s, a; xi[1:])", q)):
        if len(x) == 0:
            continue
        err = x - exact
        print(
            f"  {name:28s} error {err.mean():+.3f} ± {err.std(ddof=1) / np.sqrt(len(err)):.3f}"
            f"  |error| {np.abs(err).mean():.3f}  rank corr {spearman(x, exact):.3f}"
        )
    if len(v):
        d = v - q
        print(f"  V - greedy Q: {d.mean():+.3f} ± {d.std(ddof=1) / np.sqrt(len(d)):.3f}")


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
