"""Speed of PPO option training on the Navigation worlds: env-steps per second including the
updates, and where the time goes.

    OMP_NUM_THREADS=1 python benchmarks/speed/bench_ppo.py [--env nav1-point] [--envs 16,32,64]
        [--epochs 10] [--steps-per-env 1500] [--threads 1] [--profile] [--from CHECKPOINT]
        [--against REV]

For each number of worlds ``B``, a `PPOTrainer` of the env's preset (Table 1: 2048 env steps per
update, minibatch 256) runs ``--steps-per-env`` steps of every world from a fresh start (1500
covers the first wave of 1000-step episode ends, when HER relabels and V's eq. 2 rows arrive),
after one rollout of warm-up. Printed per B: env-steps/s of the whole loop, and the shares of
the wall time in the world's step, in acting (the actor and critic forward passes) and in the
updates (GAE, relabelled rows, eq. 2 targets and the PPO epochs). The machine's load average
(``/proc/loadavg``) is printed before and after each B: other jobs share the machine.
``--from`` measures a run's ``checkpoint.pt`` going on instead (its own worlds and settings;
later in a run the curriculum is at longer sequences and HER's rows fill their share of each
update). ``--against REV`` runs the benchmark twice in turn in a git worktree of ``REV`` and in
this tree (REV, this, REV, this: the machine's load drifts), each in its own process: the figure
of record. ``--profile`` also prints cProfile's view of the measured loop (the functions with
the most cumulative time) and the mean time of one PPO minibatch step.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch

from fdo.agents import load_trainer
from fdo.agents.options.ppo.trainer import PPOTrainer
from fdo.agents.presets import preset


def load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


class Clock:
    """Wall time spent inside a method of an object or a function of a module (the attribute
    wrapped until `restore`)."""

    def __init__(self, obj, name: str):
        self.seconds = 0.0
        self.obj, self.name, self.inner = obj, name, getattr(obj, name)
        inner = self.inner

        def timed(*args, **kwargs):
            t = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t

        setattr(obj, name, timed)

    def restore(self) -> None:
        setattr(self.obj, self.name, self.inner)


def measure(
    env: str, num_envs: int, epochs: int, steps_per_env: int, profile=False, checkpoint=None
) -> dict:
    if checkpoint is not None:  # a run's checkpoint, going on past its budget
        trainer = load_trainer(checkpoint)
        trainer.config.total_steps = 1 << 62
    else:
        trainer = PPOTrainer(preset(env, num_envs=num_envs, ppo_epochs=epochs, threads=1))
    torch.set_flush_denormal(trainer.config.flush_denormal)  # as `fdo train` runs it
    updates = trainer.stats.updates
    while trainer.stats.updates == updates:  # one rollout and its update: warm caches
        trainer.step()
    clocks = {
        "world": Clock(trainer.world, "step"),
        "act": Clock(trainer, "act"),
        "update": Clock(trainer, "run_updates"),
        # the PPO epochs (`ppo_update`, as the trainer's module calls it): per minibatch, the
        # nets' forward passes, the losses and one Adam step
        "minibatch": Clock(sys.modules[type(trainer).__module__], "ppo_update"),
    }
    profiler = cProfile.Profile() if profile else None
    st = trainer.stats
    start_steps, updates, episodes, relabelled = (
        st.env_steps,
        st.updates,
        st.episodes,
        st.relabelled,
    )
    start = time.perf_counter()
    if profiler:
        profiler.enable()
    while trainer.stats.env_steps < start_steps + steps_per_env * num_envs:
        trainer.step()
    wall = time.perf_counter() - start
    if profiler:
        profiler.disable()
        pstats.Stats(profiler).sort_stats("cumulative").print_stats(20)
        pstats.Stats(profiler).sort_stats("tottime").print_stats(15)
        n = trainer.stats.updates - updates
        print(f"one PPO minibatch step: {clocks['minibatch'].seconds / n * 1e3:.2f} ms ({n})")
    steps = trainer.stats.env_steps - start_steps
    out = {"steps_per_s": steps / wall, "wall": wall, "episodes": st.episodes - episodes}
    out.update({k: c.seconds / wall for k, c in clocks.items() if k != "minibatch"})
    out["relabelled"] = st.relabelled - relabelled
    clocks["minibatch"].restore()  # a module's function: the next B wraps it afresh
    trainer.world.close()
    return out


def side_by_side(rev: str) -> None:
    """This benchmark with the same arguments, alternately at ``rev`` and in this tree."""
    here = Path(__file__).resolve().parents[2]
    found = subprocess.run(
        ["git", "-C", str(here), "rev-parse", "--short", "--verify", "--quiet",
         f"{rev}^{{commit}}"], capture_output=True, text=True,
    )  # fmt: skip
    if found.returncode:
        raise ValueError(f"--against {rev}: not a revision of {here}")
    sha = found.stdout.strip()
    other = Path(tempfile.mkdtemp(prefix=f"fdo-{sha}-"))
    subprocess.run(["git", "-C", str(here), "worktree", "add", "--detach", str(other), sha],
                   check=True, capture_output=True)  # fmt: skip
    argv, i = [], 1
    while i < len(sys.argv):  # the arguments less --against REV, paths made absolute
        a = sys.argv[i]
        if a == "--against":
            i += 2
            continue
        argv.append(str(Path(a).resolve()) if Path(a).exists() else a)
        i += 1
    try:
        for _ in range(2):
            for name, tree in ((sha, other), ("this tree", here)):
                print(f"## {name}", flush=True)
                env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1"}
                script = tree / "benchmarks" / "speed" / "bench_ppo.py"
                if not script.exists():  # a revision from before benchmarks/speed/
                    script = tree / "benchmarks" / "bench_ppo.py"
                done = subprocess.run([sys.executable, str(script), *argv], cwd=tree, env=env)
                if done.returncode:  # it said why on stderr
                    raise SystemExit(done.returncode)
    finally:
        subprocess.run(["git", "-C", str(here), "worktree", "remove", "--force", str(other)],
                       check=False)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="nav1-point")
    ap.add_argument("--envs", default="16,32,64")
    ap.add_argument("--epochs", type=int, default=None, help="PPO epochs (default: the preset's)")
    ap.add_argument("--steps-per-env", type=int, default=1500)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--from", dest="start", default=None, help="a run's checkpoint.pt")
    ap.add_argument("--against", default=None, help="a git revision to run side by side")
    args = ap.parse_args()
    for flag, value in (("--steps-per-env", args.steps_per_env), ("--threads", args.threads)):
        if value < 1:
            raise ValueError(f"{flag} must be at least 1, got {value}")
    if args.start:
        if args.epochs is not None:
            raise ValueError("--epochs: --from measures the checkpoint with its own settings")
        c = load_trainer(args.start).config
        if c.ppo is None:
            raise ValueError(f"--from {args.start}: a DQN run of the grid world {c.env}, not PPO")
        args.env, args.envs, epochs = c.env, str(c.num_envs), c.ppo.ppo_epochs
    else:
        sizes = args.envs.split(",")
        if not all(b.strip().isdigit() and int(b) >= 1 for b in sizes):
            raise ValueError(f"--envs {args.envs}: give numbers of worlds, e.g. 16,32,64")
        own = preset(args.env)  # ValueError for an unknown preset
        if own.ppo is None:
            raise ValueError(f"--env {args.env}: a grid world, trained by the DQN, not PPO")
        epochs = own.ppo.ppo_epochs if args.epochs is None else args.epochs
        for b in sizes:  # each B's config checked now (e.g. ppo_steps a multiple of B)
            preset(args.env, num_envs=int(b), ppo_epochs=epochs, threads=1)
    if args.against:
        return side_by_side(args.against)
    torch.set_num_threads(args.threads)
    if args.start:
        print(f"from {args.start}")
    print(
        f"{args.env}, {epochs} PPO epochs, {args.steps_per_env} steps per world, "
        f"{args.threads} torch thread(s)"
    )
    print(
        "| B | env-steps/s | world | act | update | episodes | relabelled | load before | after |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for b in (int(x) for x in args.envs.split(",")):
        before = load()
        r = measure(args.env, b, epochs, args.steps_per_env, args.profile, args.start)
        print(
            f"| {b} | {r['steps_per_s']:,.0f} | {r['world']:.0%} | {r['act']:.0%} | "
            f"{r['update']:.0%} | {r['episodes']} | {r['relabelled']} | {before} | {load()} |",
            flush=True,
        )


if __name__ == "__main__":
    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
