"""How well do a Navigation agent's values predict the return where eq. 4 bootstraps from them?

    .venv/bin/python benchmarks/diagnostics/nav_values.py CHECKPOINT... [--worlds 192] [--seed 7]

Each world follows a sequence of three distinct colours with the agent's options (sampled
actions, no planner, development seed 7). Where the first subgoal is reached (state s'), eq. 4
switches the option's bootstrap to the rest of the sequence: FDO reads the multi-step value
``V(s'; xi[1:])``, the No-value ablation the next option's own critic
``V_{xi[1]}(s'; xi[2:])``. Both are read there (an FDO agent has both nets) and set against
the discounted return the episode then earned from s' (``-c`` a step, ``R_F`` at the last
subgoal; episodes that time out are left out). The same at the start, ``V(s0; xi)`` and
``V_{xi[0]}(s0; xi[1:])``. Prints per estimator the mean error (estimate - return), its RMS
and the correlation with the return.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from fdo.agents import load_agent
from fdo.agents.options.subgoals import remaining
from fdo.envs import make_batch, resolve_env_id


def rollouts(agent, env: str, worlds: int, seed: int) -> dict[str, np.ndarray]:
    c, space = agent.config, agent.space
    width = c.max_level + 1
    world = make_batch(env, worlds)
    obs = world.reset(seed=seed)
    rng = np.random.default_rng(seed)
    seq = np.full((worlds, width), space.pad, dtype=np.int64)
    seq[:, :3] = np.stack([rng.choice(space.k, 3, replace=False) for _ in range(worlds)])
    start = {"V(s0; xi)": agent.sequence_value(obs, seq).numpy(),
             "V_g(s0; xi)": agent.option_value(obs, seq).numpy()}  # fmt: skip
    has_v = agent.v is not None
    at = {k: np.full(worlds, np.nan) for k in ("V(s'; xi[1:])", "V_xi1(s'; xi[2:])")}
    stage = np.zeros(worlds, np.int64)
    t_boundary = np.full(worlds, -1)
    t_end = np.full(worlds, -1)
    rest = seq.copy()  # what is left of each sequence (a finished one keeps its last subgoal)
    for t in range(world.max_episode_steps):
        live = t_end < 0
        if not live.any():
            break
        u, _, _ = agent.act(obs, rest, rng.standard_normal((worlds, agent.n_actions)))
        obs, labels = world.step(agent.to_world(u))
        hit = live & space.reached(rest[:, 0], labels.astype(np.int64))
        first = hit & (stage == 0)
        if first.any():
            nxt = remaining(seq[first], space.pad)
            if has_v:
                at["V(s'; xi[1:])"][first] = agent.sequence_value(obs[first], nxt).numpy()
            at["V_xi1(s'; xi[2:])"][first] = agent.option_value(obs[first], nxt).numpy()
            t_boundary[first] = t
        stage += hit
        t_end[(stage == 3) & (t_end < 0)] = t
        more = hit & (stage < 3)
        rest[more] = remaining(rest[more], space.pad)
    done = (t_end >= 0) & (t_boundary >= 0)
    g, cost, rf = c.gamma, c.step_cost, c.reward_final

    def ret(steps: np.ndarray) -> np.ndarray:  # `steps` rewards, the last one paying R_F
        return -cost * (1 - g**steps) / (1 - g) + g ** (steps - 1) * rf

    out = {"done": done, "G(s0)": ret(t_end + 1.0), "G(s')": ret(t_end - t_boundary + 0.0)}
    if not has_v:
        del at["V(s'; xi[1:])"], start["V(s0; xi)"]
    return out | start | at


def report(name: str, r: dict[str, np.ndarray]) -> None:
    ok = r["done"]
    print(f"`{name}`: {ok.sum()} of {len(ok)} episodes reached all three subgoals")
    print("| estimator | mean error | RMS error | correlation with the return |")
    print("| --- | --- | --- | --- |")
    for key, v in r.items():
        if key in ("done", "G(s0)", "G(s')"):
            continue
        target = r["G(s0)"] if "s0" in key else r["G(s')"]
        e = v[ok] - target[ok]
        corr = np.corrcoef(v[ok], target[ok])[0, 1]
        print(f"| {key} | {e.mean():+.3f} | {np.sqrt((e**2).mean()):.3f} | {corr:.3f} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkpoints", nargs="+")
    p.add_argument("--worlds", type=int, default=192)
    p.add_argument("--seed", type=int, default=7)
    a = p.parse_args()
    torch.set_num_threads(1)
    for path in a.checkpoints:
        agent = load_agent(path)
        report(path, rollouts(agent, resolve_env_id(agent.config.env), a.worlds, a.seed))


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
