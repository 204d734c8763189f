"""Is an update bound by arithmetic or by per-operation overhead? Times the critics' passes of
one update (online Q and V forward + backward, lagged Q and V forwards) on a replay batch of a
training checkpoint, sequentially with 2 and 1 torch threads and as two Python threads (Q's and
V's halves) with one torch thread each.

    .venv/bin/python benchmarks/speed/bench_update_threads.py --checkpoint runs/l4-fdo/checkpoint.pt
"""

from __future__ import annotations

import argparse
import threading
import time

import torch

from fdo.agents import load_trainer


def main(checkpoint: str, reps: int) -> None:
    trainer = load_trainer(checkpoint)
    agent = trainer.agent

    def batch():
        b = trainer.buffer.sample(256, trainer.rng)
        obs, seq = torch.from_numpy(b["obs"]), torch.from_numpy(b["sequences"])
        return obs, seq, torch.from_numpy(b["next_obs"])

    d1, d2 = batch(), batch()

    def q_work(d):
        obs, seq, nxt = d
        with torch.no_grad():
            agent.q_target(nxt, seq[:, 0], seq[:, 1:])
        agent.q(obs, seq[:, 0], seq[:, 1:]).sum().backward()

    def v_work(d):
        obs, seq, nxt = d
        with torch.no_grad():
            agent.v_target(nxt[:150], seq[:150])
        agent.v(obs[:64], seq[:64]).sum().backward()

    def sequential(n):
        t = time.perf_counter()
        for _ in range(n):
            q_work(d1)
            v_work(d2)
        return (time.perf_counter() - t) / n * 1e3

    def parallel(n):
        t = time.perf_counter()
        for _ in range(n):
            th = threading.Thread(target=v_work, args=(d2,))
            th.start()
            q_work(d1)
            th.join()
        return (time.perf_counter() - t) / n * 1e3

    for threads in (2, 1):
        torch.set_num_threads(threads)
        sequential(5)
        parallel(5)
        print(
            f"{threads} torch threads: sequential {sequential(reps):.2f} ms, "
            f"Q and V in two Python threads {parallel(reps):.2f} ms"
        )


if __name__ == "__main__":
    import sys
    from pathlib import Path

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    p = argparse.ArgumentParser()
    p.add_argument("--checkpoint", required=True, help="a training checkpoint.pt (with replay)")
    p.add_argument("--reps", type=int, default=40)
    a = p.parse_args()
    run(main, a.checkpoint, a.reps)
