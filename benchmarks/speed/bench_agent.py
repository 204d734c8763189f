"""Training speed, where the time goes, and replay memory (targets: >= 2,000 env-steps/s, < 4 GiB).

    .venv/bin/python benchmarks/speed/bench_agent.py --env letter --steps 60000
    .venv/bin/python benchmarks/speed/bench_agent.py --env letter --num-envs 64 --update-every 32 \
        --goal-planes 2

Runs Algorithm 1 with the preset's settings past ``learning_starts``, timing the four parts of
a vector step (acting, world step, episode bookkeeping incl. HER and storage, updates), then
fills a replay buffer of 1M transitions and reports the process's resident memory.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np
import torch

from fdo.agents import preset
from fdo.agents.off_policy.replay import EpisodeReplay
from fdo.agents.options.dqn.trainer import DQNTrainer


def timed(obj, name, bucket):
    fn = getattr(obj, name)

    def wrapper(*a, **k):
        t = time.perf_counter()
        out = fn(*a, **k)
        bucket[name] = bucket.get(name, 0.0) + time.perf_counter() - t
        return out

    setattr(obj, name, wrapper)


def speed(env: str, steps: int, overrides: dict) -> None:
    cfg = preset(
        env,
        total_steps=10 * steps,
        buffer_size=200_000,
        learning_starts=10_000,
        eval_every=10**12,
        **overrides,
    )
    trainer = DQNTrainer(cfg)
    while trainer.stats.env_steps < cfg.dqn.learning_starts:
        trainer.step()
    bucket: dict[str, float] = {}
    for name in ("act", "update", "store_episode", "start_episodes"):
        timed(trainer, name, bucket)
    timed(trainer.world, "step", bucket)
    s0, u0, t0 = trainer.stats.env_steps, trainer.stats.updates, time.perf_counter()
    while trainer.stats.env_steps < s0 + steps:
        trainer.step()
    dt = time.perf_counter() - t0
    n, u = trainer.stats.env_steps - s0, trainer.stats.updates - u0
    print(
        f"{env}: {n / dt:,.0f} env-steps/s, {u / dt:.1f} updates/s "
        f"({cfg.num_envs} envs, update every {cfg.dqn.q_update_every} env steps, "
        f"batch {cfg.dqn.batch_size})"
    )
    other = dt - sum(bucket.values())
    for name, t in sorted(bucket.items(), key=lambda kv: -kv[1]) + [("other", other)]:
        print(
            f"  {name:18s} {100 * t / dt:5.1f}%  "
            f"({1e3 * t / max(1, n // cfg.num_envs):.2f} ms per vector step)"
        )


def memory(env: str) -> None:
    from fdo.envs import make_batch, resolve_env_id

    world = make_batch(resolve_env_id(env), 1)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    buf = EpisodeReplay(1_000_000, world.observation_shape, 6, 10, packed=world.binary_observations)
    for arr in (
        buf.frames,
        buf.actions,
        buf.rewards,
        buf.sequences,
        buf.beta,
        buf.boot_offset,
        buf.has_boot,
        buf.mc_sub,
        buf.mc_end,
        buf.valid,
    ):
        arr[...] = 1  # touch every page
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    nbytes = sum(a.nbytes for a in vars(buf).values() if isinstance(a, np.ndarray))
    print(
        f"{env}: 1M-transition replay = {nbytes / 2**20:,.0f} MiB of arrays; "
        f"peak RSS {before:,.0f} -> {after:,.0f} MiB"
    )


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--env", default="letter")
    p.add_argument("--steps", type=int, default=60_000)
    p.add_argument("--num-envs", type=int, default=32)
    p.add_argument("--update-every", type=int, default=32)
    p.add_argument("--goal-planes", type=int, default=0)
    p.add_argument("--cnn-bf16", action="store_true")
    p.add_argument("--method", default="fdo", help="fdo, option, gcn-ltl or gru-ltl")
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    speed(
        a.env,
        a.steps,
        dict(
            num_envs=a.num_envs,
            q_update_every=a.update_every,
            v_update_every=a.update_every,
            goal_planes=a.goal_planes,
            cnn_bf16=a.cnn_bf16,
            method=a.method,
        ),
    )
    memory(a.env)


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
