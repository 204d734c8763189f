"""An experiment grid's runs in a pool of local processes: one run per job, resumed if it was
interrupted, stopped with the grid (each run saves at the end of its training step), and a
worker that outlives its grid process stops the same way (`fdo.evaluate.experiments` builds the
jobs and runs them here or on Ray)."""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import signal
import sys
import threading
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from fdo.agents.config import TrainConfig


@dataclass(frozen=True)
class Job:
    """One training run of a grid: its config (as a dict, to cross process boundaries)."""

    env: str
    variant: str
    seed: int
    config: dict
    out: str
    device: str = "cpu"
    """Where its nets train (``cpu``, ``cuda``, ``cuda:N``): a run option, not in ``config``."""

    @property
    def label(self) -> str:
        return f"{self.env}/{self.variant}/seed{self.seed}"


@dataclass(frozen=True)
class JobResult:
    label: str
    out: str
    status: str  # "finished", "skipped", "failed" or "stopped" (the grid was stopped)
    seconds: float = 0.0
    error: str = ""


def is_finished(run_dir: Path) -> bool:
    return (Path(run_dir) / "done.json").exists()


def run_job(job: Job) -> JobResult:
    """Train one run to the end, resuming if it was interrupted. Never raises: a failure is a
    result, so that one bad run does not stop the rest of the grid."""
    from fdo.agents.run import run_lock, train
    from fdo.evaluate.during_training import evaluate_trainer

    out = Path(job.out)
    if is_finished(out):
        return JobResult(job.label, job.out, "skipped")
    if _worker.stopping:  # queued before the grid stopped: do not start it
        return JobResult(job.label, job.out, "stopped")
    t0 = time.time()
    _worker.in_job = True
    try:
        config = TrainConfig.from_dict(job.config)
        out.mkdir(parents=True, exist_ok=True)
        with run_lock(out):  # before anything in the folder is touched: it may be live
            if is_finished(out):  # by another grid, since the check above
                return JobResult(job.label, job.out, "skipped")
            if not (out / "checkpoint.pt").exists():
                for partial in ("progress.csv", "evals.csv", "config.json", "tb"):
                    path = out / partial
                    if path.is_dir():
                        shutil.rmtree(path)
                    elif path.exists():
                        path.unlink()
            trainer = train(
                config,
                out,
                resume=True,
                progress=False,
                evaluator=evaluate_trainer,
                locked=True,
                device=job.device,
            )
            seconds = time.time() - t0
            done = {"env_steps": trainer.stats.env_steps, "seconds": round(seconds, 1)}
            (out / "done.json").write_text(json.dumps(done) + "\n")
        return JobResult(job.label, job.out, "finished", seconds)
    except KeyboardInterrupt:
        if not _worker.active:
            raise
        _worker.stopping = True  # saved at the end of its step (fdo.agents.run): resumable
        return JobResult(job.label, job.out, "stopped", time.time() - t0)
    except Exception as err:  # reported with the grid's summary
        tail = traceback.format_exc(limit=3)
        return JobResult(job.label, job.out, "failed", time.time() - t0, f"{err!r}\n{tail}")
    finally:
        _worker.in_job = False


class _Worker:
    """What a grid's pool worker knows of itself (module state of that process)."""

    active = False  # this process is a pool worker (`_worker_init` ran)
    in_job = False  # `run_job` is running
    stopping = False  # the grid asked it to stop (SIGTERM) or its grid process died


_worker = _Worker()

PARENT_POLL_S = 0.5
"""How often a pool worker checks that its grid process is still alive."""


def _worker_init(parent: int) -> None:
    """Set up a pool worker of ``_run_local``. The terminal's Ctrl-C reaches the whole process
    group, so the worker ignores SIGINT and lets its grid decide: the grid sends it one SIGTERM
    and waits. A SIGTERM (one or many) stops the run in progress at the end of its training
    step, saved and resumable, and starts no further run. A thread watches the grid process: if
    it dies (``kill -9``), the worker stops the same way and exits instead of waiting for ever
    for work that will not come, still holding a run folder."""
    from fdo.agents import base

    _worker.active = True
    base.SECOND_SIGNAL_INTERRUPTS = False
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _worker_stop)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _worker_stop(signum, frame) -> None:
    """SIGTERM outside a run's training loop (which defers it to the end of its step)."""
    first = not _worker.stopping
    _worker.stopping = True
    if first and _worker.in_job:
        raise KeyboardInterrupt(signal.Signals(signum).name)


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os.kill(os.getpid(), signal.SIGTERM)  # what the grid would have sent: stop, and save
    while not _worker.stopping or _worker.in_job:
        time.sleep(0.05)
    os._exit(0)


class Terminated(Exception):
    """The grid's process got SIGTERM (``kill``, a batch scheduler's time limit)."""


class RunsKilled(Exception):
    """A stopped grid was stopped again while its runs were saving: they were killed, and
    resume from their last checkpoints."""


def _raise_terminated(signum, frame):
    raise Terminated(f"signal {signum}")


def _run_local(jobs: list[Job], workers: int, on_result) -> list[JobResult]:
    """Jobs in a pool of spawned processes. If the grid is stopped (Ctrl-C, SIGTERM) its runs
    stop with it: a worker left behind would go on writing into a run folder that a restarted
    grid resumes at the same time. Each run in progress first finishes its training step and
    saves a checkpoint (the grid waits for that; a second Ctrl-C or SIGTERM stops them at once,
    losing what they did since their last checkpoint); the same grid resumes them. A worker
    whose grid process dies (``kill -9``) stops its run the same way and exits."""
    if not jobs:
        return []
    results = []
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(jobs)),
        mp_context=context,
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main else None
    futures = []
    try:
        futures = [pool.submit(run_job, job) for job in jobs]
        for future in as_completed(futures):
            results.append(future.result())
            if on_result:
                on_result(results[-1])
    except BaseException:
        _stop_pool(pool, futures)
        raise
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)
    pool.shutdown(wait=True)
    return results


def _stop_pool(pool: ProcessPoolExecutor, futures) -> None:
    """Ask every worker to stop (one SIGTERM: its run saves at the end of its step) and wait
    for them to exit; a second Ctrl-C or SIGTERM meanwhile kills them."""
    processes = list((pool._processes or {}).values())  # no public way before 3.14
    running = any(f.running() for f in futures)
    pool.shutdown(wait=False, cancel_futures=True)  # no run starts now
    for process in processes:
        if process.is_alive():
            process.terminate()
    try:
        if running:
            print(
                "stopping: the runs in progress save a checkpoint at the end of their training "
                "step (Ctrl-C again to stop them at once, losing what they did since their "
                "last checkpoint)...",
                file=sys.stderr,
                flush=True,
            )
        for process in processes:
            process.join()
    except BaseException:
        for process in processes:
            process.kill()
        for process in processes:
            process.join()
        raise RunsKilled("the runs in progress were killed before they saved") from None
    pool.shutdown(wait=True)
