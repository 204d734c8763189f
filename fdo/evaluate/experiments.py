"""The paper's experiment grids (methods x worlds x seeds) and the machinery that runs them.

A grid is a set of *variants* (a label and the config fields it changes) crossed with worlds and
seeds. Every run is an independent process-level job with its own seed, writing a normal
training run directory (``fdo.agents.run``) at ``OUT/<world>/<variant>/seed<k>``:

* a finished run (``done.json``, written after ``train`` returns) is skipped;
* an interrupted one resumes from its ``checkpoint.pt`` (``train(..., resume=True)``);
* one that died before its first checkpoint starts over (its partial logs are removed, since a
  fresh start would append to them).

Backends: ``local`` runs jobs in a ``ProcessPoolExecutor`` (spawned processes: no forked torch
state); ``ray`` submits each as a ``ray.remote(num_cpus=1)`` task with one torch thread, on a
local instance that it starts and stops (``workers`` CPUs, default all) or, with ``address`` (or
``$RAY_ADDRESS``), on a running cluster (``fdo`` must then be installed on every node and the
output folder must be on a shared filesystem). The ``device`` (``cpu`` unless asked) is every
local job's: with ``cuda`` the pool's runs share the GPU; a Ray task reserves no GPU, so a Ray
grid takes the CPU only.
"""

from __future__ import annotations

import logging
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from fdo.agents.config import TrainConfig
from fdo.agents.presets import TRAIN_PRESETS, preset
from fdo.evaluate.pool import (
    Job,
    JobResult,
    _run_local,
    is_finished,
    run_job,
)


@dataclass(frozen=True)
class Grid:
    name: str
    description: str
    envs: tuple[str, ...]
    variants: dict[str, dict] = field(default_factory=dict)
    """Variant label -> the config fields it sets (on top of the world's preset)."""
    config: dict = field(default_factory=dict)
    """Config fields every run of the grid sets (on top of the world's preset); the ones given
    to ``grid_jobs`` (``--set``), then the variant's, take precedence."""


FIG9_TASKS = ("long:4", "long:6", "long:8")
"""A.6's evaluation: DNF tasks of 3 terms of d letters without repetition. The paper's text
does not give the depths d; these span what the worlds' 8 letters allow (d <= 8)."""

ROOM_GRID_WORLDS = ("letter", "room-ego")
"""Figures 5 and 7's worlds. Room is run with the agent-centred view (``fdo/RoomEgo-v0``, the
same world and tasks): from the fixed full-map view our critics learned nothing spatial within
the budgets tried (docs/benchmarks.md, "Room"), for every method alike. ``fdo experiment fig5
--envs room`` is refused; train the full-map Room with ``fdo train --env room``."""

V_FLOOR = {"v_q_floor": True}
"""The project's FDO variant beside the paper's (not in the paper): V's eq. 2 target floored at
the lagged critic's greedy value (``DQNConfig.v_q_floor``; docs/methods/options-dqn.md, "V floor").
It is in the grids where it was measured against the paper's FDO (Figures 5 and 9)."""

GRIDS: dict[str, Grid] = {
    g.name: g
    for g in (
        Grid(
            "fig5",
            "Figure 5: FDO against the Option, GCN-LTL and GRU-LTL baselines (A.4)",
            ROOM_GRID_WORLDS,
            {
                "fdo": {},
                "fdo-vfloor": V_FLOOR,
                "option": {"method": "option"},
                "gcn-ltl": {"method": "gcn-ltl"},
                "gru-ltl": {"method": "gru-ltl"},
            },
        ),
        Grid(
            "fig7",
            "Figure 7: ablations of FDO (no HER, no multi-step value V, GRU sequence encoder)",
            ROOM_GRID_WORLDS,
            {
                "fdo": {},
                "no-her": {"use_her": False},
                "no-value": {"use_value": False},
                "gru": {"encoder": "gru"},
            },
        ),
        Grid(
            "fig8",
            "Figure 8: FDO against its No-value ablation with the Point robot on Nav1 and Nav2 "
            "(PPO options)",
            ("nav1-point", "nav2-point"),
            {"fdo": {}, "no-value": {"use_value": False}},
        ),
        Grid(
            "fig11",
            "Figure 11: the Car robot on Nav1: FDO, No-value and the myopic Option baseline "
            "(PPO options)",
            ("nav1-car",),
            {"fdo": {}, "no-value": {"use_value": False}, "option": {"method": "option"}},
        ),
        Grid(
            "fig9",
            "Figure 9 (A.6): long horizons, FDO against GCN-LTL on 10x10, 15x15 and 20x20 maps, "
            "evaluated on DNF tasks of 3 terms of depth 4, 6 and 8",
            ("letter10", "letter15", "letter20"),
            {"fdo": {}, "fdo-vfloor": V_FLOOR, "gcn-ltl": {"method": "gcn-ltl"}},
            {"eval_tasks": FIG9_TASKS},
        ),
    )
}


def grid_jobs(
    grid: Grid,
    out: Path,
    seeds: int | Sequence[int] = 5,
    steps: int | None = None,
    overrides: dict | None = None,
    envs: list[str] | None = None,
    variants: list[str] | None = None,
    threads: int = 1,
) -> list[Job]:
    """The runs of ``grid``: each world x variant x seed (``seeds``: a count, meaning seeds
    0 .. seeds-1, or the seeds themselves), optionally restricted to some ``envs`` /
    ``variants``; ``steps`` and ``overrides`` apply to every run.

    Seed-major order (every world and variant of seed 0, then of seed 1, ...): a pool works
    through the list in order, so a grid stopped early holds complete comparisons."""
    for what, chosen, known in (("world", envs, grid.envs), ("variant", variants, grid.variants)):
        unknown = sorted(set(chosen or ()) - set(known))
        if unknown:
            raise ValueError(
                f"{grid.name} has no {what} {', '.join(unknown)}; it has {', '.join(known)}"
            )
    seed_list = list(range(seeds)) if isinstance(seeds, int) else sorted(set(seeds))
    if not seed_list or min(seed_list) < 0:
        raise ValueError(f"seeds must be a positive count or non-negative seeds, got {seeds!r}")
    fields = {**grid.config, "threads": threads, **(overrides or {})}
    if steps is not None:
        fields["total_steps"] = steps
    jobs = []
    for seed in seed_list:
        for env in grid.envs:
            if envs and env not in envs:
                continue
            for name, variant in grid.variants.items():
                if variants and name not in variants:
                    continue
                values = {**fields, **variant, "seed": seed}
                if env in TRAIN_PRESETS:
                    config = preset(env, **values)
                else:
                    config = TrainConfig(env=env, **values)
                run_dir = Path(out) / env / name / f"seed{seed}"
                jobs.append(Job(env, name, seed, config.to_dict(), str(run_dir)))
    return jobs


def run_jobs(
    jobs: list[Job],
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    on_result: Callable[[JobResult], None] | None = None,
) -> list[JobResult]:
    """Run ``jobs`` (finished ones are skipped without starting a process)."""
    results = [JobResult(j.label, j.out, "skipped") for j in jobs if is_finished(Path(j.out))]
    todo = [j for j in jobs if not is_finished(Path(j.out))]
    for r in results:
        if on_result:
            on_result(r)
    if backend == "local":
        results += _run_local(todo, workers or os.cpu_count() or 1, on_result)
    elif backend == "ray":
        results += _run_ray(todo, address, workers, on_result)
    else:
        raise ValueError(f"unknown backend {backend!r}: use 'local' or 'ray'")
    return results


def _import_ray():
    try:
        import ray
    except ImportError:
        raise RuntimeError(
            "the ray backend needs Ray: pip install 'fdo[ray]' (or 'ray>=2.9'), "
            "or use --backend local"
        ) from None
    return ray


RAY_OBJECT_STORE_BYTES = 128 * 2**20
"""A small object store for a local instance: tasks pass only a Job and a JobResult through it,
and Ray's default (30% of RAM, in /dev/shm) fails or warns on small machines and in containers."""


def _shm_bytes() -> int:
    try:
        stat = os.statvfs("/dev/shm")
    except OSError:
        return 0
    return stat.f_bavail * stat.f_frsize


def _ray_init(ray, address: str | None, workers: int | None) -> None:
    """Join ``address`` (else ``$RAY_ADDRESS``), or start a quiet local instance of ``workers``
    CPUs (default: all of this machine's)."""
    address = address or os.environ.get("RAY_ADDRESS") or "local"
    if address != "local":
        ray.init(address=address, logging_level=logging.WARNING)
        return
    options = {}
    if _shm_bytes() < RAY_OBJECT_STORE_BYTES:  # keep the object store off a full /dev/shm
        options["_plasma_directory"] = tempfile.gettempdir()
    ray.init(
        address="local",
        num_cpus=workers,
        object_store_memory=RAY_OBJECT_STORE_BYTES,
        include_dashboard=False,
        logging_level=logging.WARNING,
        **options,
    )


def _run_ray(
    jobs: list[Job], address: str | None, workers: int | None, on_result
) -> list[JobResult]:
    ray = _import_ray()
    if not jobs:
        return []
    # One torch thread per task (each reserves one CPU), and absolute run folders: a worker on
    # another node does not share the driver's working directory.
    jobs = [
        replace(job, out=str(Path(job.out).absolute()), config={**job.config, "threads": 1})
        for job in jobs
    ]
    started = not ray.is_initialized()
    if started:
        _ray_init(ray, address, workers)
    try:
        remote = ray.remote(num_cpus=1)(run_job)
        pending = {remote.remote(job): job for job in jobs}
        results = []
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            job = pending.pop(ready[0])
            try:
                result = ray.get(ready[0])
            except Exception as err:  # the worker itself died (run_job never raises)
                result = JobResult(job.label, job.out, "failed", error=repr(err))
            results.append(result)
            if on_result:
                on_result(result)
        return results
    finally:
        if started:
            ray.shutdown()


def run_grid(
    grid: Grid | str,
    out: Path,
    seeds: int | Sequence[int] = 5,
    steps: int | None = None,
    workers: int | None = None,
    backend: str = "local",
    address: str | None = None,
    overrides: dict | None = None,
    envs: list[str] | None = None,
    variants: list[str] | None = None,
    on_result: Callable[[JobResult], None] | None = None,
    device=None,
) -> list[JobResult]:
    """Run a named grid (``GRIDS``) or a custom one. On the local backend each job gets
    ``cores // workers`` torch threads; on Ray, one (it reserves one CPU per task), and
    ``workers`` is the CPU count of the local instance it starts (ignored with ``address``).
    ``device`` (``auto``, ``cpu``, ``cuda``, ``cuda:N``; None, the CPU): where every local
    job trains (a GPU is shared by the pool's runs)."""
    from fdo.nets.device import resolve_device

    if isinstance(grid, str):
        if grid not in GRIDS:
            raise ValueError(f"unknown experiment {grid!r}; known: {', '.join(GRIDS)}")
        grid = GRIDS[grid]
    device = resolve_device(device)  # a GPU that is not here: refused before any job starts
    if backend == "ray" and device.type != "cpu":
        raise ValueError(
            f"device {str(device)!r}: a Ray task reserves one CPU and no GPU; train on a GPU "
            "with the local backend"
        )
    if backend == "ray":
        _import_ray()  # fail before any work
        threads = 1
    else:
        threads = max(1, (os.cpu_count() or 1) // (workers or os.cpu_count() or 1))
    jobs = grid_jobs(grid, out, seeds, steps, overrides, envs, variants, threads)
    jobs = [replace(job, device=str(device)) for job in jobs]
    return run_jobs(jobs, backend, workers, address, on_result)
