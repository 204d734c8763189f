"""Each net's share of a PPO update's gradient, and how much the global norm clip scales it.

    .venv/bin/python benchmarks/diagnostics/nav_grad_shares.py RUN/checkpoint.pt... [--rollouts 3]

The three nets (actor, option critic, V) are separate, but their losses are summed into one
Adam step whose gradient is clipped to ``grad_clip`` (Table 1: 0.5) over all of them, so a
large V gradient shrinks the actor's step on that minibatch. Goes on from a run's checkpoint
for a few rollouts and prints, over the minibatches, the median pre-clip norm of each net, the
share of minibatches clipped, the median clip factor and its spread (the 10th-90th
percentiles: with Adam a constant factor changes nothing, a varying one reweights
minibatches).
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from fdo.agents import load_trainer


def shares(path: str, rollouts: int) -> tuple[dict[str, np.ndarray], float]:
    trainer = load_trainer(path)
    trainer.config.total_steps = 1 << 62
    torch.set_flush_denormal(trainer.config.flush_denormal)
    agent = trainer.agent
    nets = {"actor": agent.actor, "critic": agent.critic}
    if agent.v is not None:
        nets["V"] = agent.v
    rec: dict[str, list[float]] = {k: [] for k in (*nets, "total")}
    clip = torch.nn.utils.clip_grad_norm_

    def measuring_clip(params, max_norm, **kw):
        for name, net in nets.items():
            g = [p.grad for p in net.parameters() if p.grad is not None]
            rec[name].append(float(torch.linalg.vector_norm(torch.stack(
                [torch.linalg.vector_norm(x) for x in g]))) if g else 0.0)  # fmt: skip
        total = clip(params, max_norm, **kw)
        rec["total"].append(float(total))
        return total

    torch.nn.utils.clip_grad_norm_ = measuring_clip
    try:
        stop = trainer.stats.env_steps + rollouts * trainer.config.ppo.ppo_steps
        while trainer.stats.env_steps < stop:  # each rollout of ppo_steps, then its update
            trainer.step()
    finally:
        torch.nn.utils.clip_grad_norm_ = clip
        trainer.world.close()
    return {k: np.array(v) for k, v in rec.items()}, trainer.config.grad_clip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkpoints", nargs="+")
    p.add_argument("--rollouts", type=int, default=3)
    a = p.parse_args()
    torch.set_num_threads(1)
    head = "| run | minibatches | actor norm | critic norm | V norm | clipped | clip factor "
    print(head + "(p10 / median / p90) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for path in a.checkpoints:
        r, max_norm = shares(path, a.rollouts)
        factor = np.minimum(1.0, max_norm / r["total"])
        v = f"{np.median(r['V']):.3f}" if "V" in r else "-"
        print(
            f"| `{path}` | {len(r['total'])} | {np.median(r['actor']):.3f} | "
            f"{np.median(r['critic']):.3f} | {v} | {np.mean(r['total'] > max_norm):.0%} | "
            f"{np.percentile(factor, 10):.3f} / {np.median(factor):.3f} / "
            f"{np.percentile(factor, 90):.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
