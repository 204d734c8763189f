"""A training run: a learner (Algorithm 1, ``fdo.agents.options.dqn.trainer``, or a baseline)
with what a user wants around it.

The run directory holds ``config.json`` (the full config), ``progress.csv`` and TensorBoard
events (training statistics), ``evals.csv`` (the zero-shot learning curve: x = env steps),
``checkpoint.pt`` (resumable), ``agent.pt`` (weights only, small; at every checkpoint and the end)
and, with ``snapshot_every``, ``snapshots/agent-<N>.pt`` (the weights at N env steps).
A run holds a lock on its directory (``.lock``): a second ``train`` into it is refused.

The zero-shot learning curve needs the planner and the evaluation, which sit above this layer:
the caller passes them in as ``evaluator`` (``fdo.evaluate.evaluate_trainer``); without one a
run logs no evaluations.
"""

from __future__ import annotations

import csv
import json
import os
import time
from collections.abc import Callable
from contextlib import contextmanager, nullcontext
from pathlib import Path

import numpy as np
import torch

from fdo.agents import load_trainer
from fdo.agents.base import BaseTrainer, TrainingError, _DeferredInterrupt, run_lock
from fdo.agents.checkpoint import remove_stale_temporaries, save_atomic, save_trainer
from fdo.agents.config import TrainConfig
from fdo.agents.off_policy.layer import OffPolicyTrainer
from fdo.logic.ttl.sampling import family_sampler
from fdo.nets.device import resolve_device

Evaluator = Callable[[BaseTrainer, int], dict]
"""``evaluator(trainer, episodes)``: one summary (success, episode_return, steps, optimality as
(mean, ci)) per family of ``config.eval_tasks``, in that order."""

PROGRESS_FIELDS = [
    "env_steps",
    "seconds",
    "steps_per_s",
    "updates",
    "level",
    "epsilon",
    "train_success",
    "level_success",
    "critic_loss",
    "v_loss",
    "episodes",
    "relabelled",
]
EVAL_FIELDS = [
    "env_steps",
    "family",
    "episodes",
    "success",
    "success_ci",
    "return",
    "return_ci",
    "steps",
    "optimality",
    "optimality_ci",
]


def _append(path: Path, fields: list[str], row: dict) -> None:
    new = not path.exists()
    with path.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        if new:
            w.writeheader()
        w.writerow(row)


def _truncate(path: Path, env_steps: int) -> None:
    """Keep the header and the whole rows logged at or before ``env_steps`` (the checkpoint's:
    the resume logs the later ones again). A row cut short (no final newline, a wrong number of
    fields, no step count: what a full disk or a kill leaves) is dropped too, else the next row
    would be glued to it. Rewritten by a rename: an interruption leaves the file as it was."""
    if not path.exists():
        return
    lines = [ln for ln in path.read_text(errors="replace").splitlines(True) if ln.endswith("\n")]
    if not lines:  # not even a whole header: the run writes the file anew
        path.unlink()
        return
    header = next(csv.reader([lines[0]]))
    width = len(header)
    if "q_loss" in header:  # the column's name before the rename of Stats.critic_loss
        lines[0] = ",".join("critic_loss" if h == "q_loss" else h for h in header) + "\n"
    keep = lines[:1]
    for line in lines[1:]:
        fields = next(csv.reader([line]), [])
        try:
            whole = len(fields) == width and int(fields[0]) <= env_steps
        except ValueError:
            whole = False
        if whole:
            keep.append(line)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text("".join(keep))
    os.replace(tmp, path)


def make_trainer(config: TrainConfig, device: str | torch.device | None = None) -> BaseTrainer:
    """The learner of ``config`` (its row of `fdo.agents.LEARNERS`: the method's family on the
    world's actions) on ``device`` (`fdo.nets.device.resolve_device`: ``auto``, ``cpu``,
    ``cuda``, ``cuda:N``; None, the CPU)."""
    from fdo.agents import learner_for

    return learner_for(config).trainer(config, device)


def train(
    config: TrainConfig,
    out_dir: Path,
    resume: bool = False,
    progress: bool = True,
    log_every: int | None = None,
    evaluator: Evaluator | None = None,
    locked: bool = False,
    device: str | torch.device | None = None,
) -> BaseTrainer:
    """Train into ``out_dir`` under its lock (``locked``: the caller holds ``run_lock(out_dir)``
    already, having taken it before touching anything in the directory). ``device``: where the
    nets train and are evaluated (``auto``, ``cpu``, ``cuda``, ``cuda:N``; None, the CPU); a
    run option, not in ``config``: a run started on one device resumes on any."""
    from fdo.agents import learner_for

    device = resolve_device(device)  # a GPU that is not here: refused before anything is done
    learner_for(config)  # and a learner that does not train this config
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with nullcontext() if locked else run_lock(out_dir):
        remove_stale_temporaries(out_dir)  # of a save killed midway: no save is in flight now
        trainer = _open_run(config, out_dir, resume, device)
        _run(trainer, out_dir, progress, log_every, evaluator)
    return trainer


def _open_run(config: TrainConfig, out_dir: Path, resume: bool, device=None) -> BaseTrainer:
    ckpt = out_dir / "checkpoint.pt"
    logs = [n for n in ("progress.csv", "evals.csv") if (out_dir / n).exists()]
    if resume and ckpt.exists():
        trainer = load_trainer(ckpt, config, device)
        _truncate(out_dir / "progress.csv", trainer.stats.env_steps)  # logged after the save
        _truncate(out_dir / "evals.csv", trainer.stats.last_eval)
        trainer.config.save(out_dir / "config.json")  # an extended budget is recorded too
        return trainer
    if logs and resume:
        raise FileExistsError(
            f"{out_dir} has logs ({', '.join(logs)}) but no checkpoint.pt to resume from; "
            "remove the logs or use another --out"
        )
    if logs:
        raise FileExistsError(f"{out_dir} already holds a run; pass --resume or another --out")
    trainer = make_trainer(config, device)
    for family in config.eval_tasks:  # e.g. long:9 on 8 letters: fail now, not at 1st eval
        family_sampler(family)(np.random.default_rng(0), trainer.world.propositions)
    config.save(out_dir / "config.json")
    return trainer


def _run(trainer, out_dir: Path, progress: bool, log_every, evaluator) -> None:
    c, st = trainer.config, trainer.stats
    torch.set_num_threads(c.threads or torch.get_num_threads())
    torch.set_flush_denormal(c.flush_denormal)  # FTZ/DAZ of this thread (and those it starts)
    writer = _tensorboard(out_dir)
    log_every = log_every or max(c.num_envs, min(10_000, c.total_steps // 50))
    t0, s0 = time.time(), st.env_steps
    next_log = (st.env_steps // log_every + 1) * log_every
    next_eval = (max(st.last_eval, 0) // c.eval_every + 1) * c.eval_every
    next_ckpt = (st.env_steps // c.checkpoint_every + 1) * c.checkpoint_every
    snap = c.snapshot_every
    next_snap = (st.env_steps // snap + 1) * snap if snap else None
    evaluates = evaluator is not None and trainer.evaluable
    bar = (
        _Bar(c.total_steps, st.env_steps, c.eval_every if evaluates else None, st.last_eval)
        if progress
        else None
    )

    def evaluate_now() -> None:
        nonlocal next_eval
        if evaluator is not None and trainer.evaluable:
            shown = bar.evaluating(c.eval_tasks, c.eval_episodes, st.env_steps) if bar else None
            with shown or nullcontext():
                results = evaluator(trainer, c.eval_episodes)
            for family, s in results.items():
                _append(out_dir / "evals.csv", EVAL_FIELDS, _eval_row(st.env_steps, family, s))
                if writer:
                    writer.add_scalar(f"eval/{family}/success", s.success[0], st.env_steps)
                    writer.add_scalar(f"eval/{family}/optimality", s.optimality[0], st.env_steps)
                    writer.add_scalar(f"eval/{family}/return", s.episode_return[0], st.env_steps)
            if bar:
                bar.evaluated(st.env_steps, {f: s.success[0] for f, s in results.items()})
        st.last_eval = st.env_steps
        next_eval = (st.env_steps // c.eval_every + 1) * c.eval_every

    stepping = False
    interrupt = _DeferredInterrupt()
    try:
        interrupt.install()
        if st.last_eval < st.env_steps and (
            st.env_steps >= next_eval or st.env_steps >= c.total_steps
        ):
            evaluate_now()  # an evaluation the interrupted run did not finish
        while st.env_steps < c.total_steps:
            stepping = interrupt.stepping = True
            trainer.step()
            stepping = interrupt.stepping = False
            interrupt.deliver()  # a Ctrl-C or SIGTERM during the step: now, with it whole
            if st.env_steps >= next_log:
                next_log += log_every
                row = _progress_row(trainer, t0, s0)
                _append(out_dir / "progress.csv", list(row), row)
                if writer:
                    for k, v in row.items():
                        writer.add_scalar(f"train/{k}", v, st.env_steps)
                if bar:
                    bar.update(st.env_steps, row)
            if st.env_steps >= next_eval or st.env_steps >= c.total_steps:
                evaluate_now()
            if st.env_steps >= next_ckpt:
                next_ckpt += c.checkpoint_every
                _save(trainer, out_dir)
            if next_snap is not None and st.env_steps >= next_snap:
                snapshot = out_dir / "snapshots" / f"agent-{next_snap}.pt"  # Figure 9's budgets
                save_atomic(trainer.agent.export(), snapshot)
                next_snap += snap
    except BaseException as err:
        # Save on the way out (an error in an evaluation, Ctrl-C between steps), so no step
        # since the last checkpoint is lost; not from inside a step (its state is half-done)
        # and not a diverged run (its weights are not worth keeping).
        if not stepping and not isinstance(err, TrainingError):
            _save(trainer, out_dir)
        raise
    finally:
        interrupt.uninstall()
        torch.set_flush_denormal(False)  # the process's default again, after the run
        if bar:
            bar.close()
        if writer:
            writer.close()
    _save(trainer, out_dir)
    (out_dir / "curriculum.json").write_text(json.dumps(trainer.curriculum.history))


def _save(trainer: BaseTrainer, out_dir: Path) -> None:
    save_trainer(trainer, out_dir / "checkpoint.pt")
    save_atomic(trainer.agent.export(), out_dir / "agent.pt")


def _progress_row(trainer: BaseTrainer, t0: float, s0: int) -> dict:
    st = trainer.stats
    recent = st.recent[-trainer.config.level_window :]
    dt = max(1e-9, time.time() - t0)
    return dict(
        env_steps=st.env_steps,
        seconds=round(dt, 1),
        steps_per_s=round((st.env_steps - s0) / dt),
        updates=st.updates,
        level=trainer.curriculum.level,
        epsilon=round(trainer.epsilon(), 4) if isinstance(trainer, OffPolicyTrainer) else 0.0,
        train_success=round(sum(s for s, _ in recent) / max(1, len(recent)), 4),
        level_success=round(trainer.curriculum.success_rate, 4),
        critic_loss=round(st.critic_loss, 6),
        v_loss=round(st.v_loss, 6),
        episodes=st.episodes,
        relabelled=st.relabelled,
        **trainer.progress_extra(),
    )


def _eval_row(steps: int, family: str, s) -> dict:
    return dict(
        env_steps=steps,
        family=family,
        episodes=s.episodes,
        success=round(s.success[0], 4),
        success_ci=round(s.success[1], 4),
        **{"return": round(s.episode_return[0], 4)},
        return_ci=round(s.episode_return[1], 4),
        steps=round(s.steps[0], 2),
        optimality=round(s.optimality[0], 4),
        optimality_ci=round(s.optimality[1], 4),
    )


def _tensorboard(out_dir: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # tensorboard is a dependency; tolerate a trimmed install
        return None
    return SummaryWriter(str(out_dir / "tb"))


class _Bar:
    """The training bar, in up to three lines::

        train ━━━━━━━━━━━━━━━━━━━━━━━━ 200,000/1,000,000 steps  0:00:50 left incl. evals
          20,000 steps/s   train success (level 3) 0.52
          eval success at 200,000 steps: dnf 0.93 recursive 0.80

    The time left counts the evaluations still due (``eval_every``: their number), each costed
    at the mean of those timed so far; until one has been timed it reads ``0:00:40 + 8 untimed
    evals``. The training success is that of the recent training episodes (at the curriculum
    level shown); the zero-shot score is the last evaluation's. ``clock`` (seconds) is the time
    it reads, ``console`` (rich's) where it draws."""

    def __init__(
        self,
        total: int,
        done: int,
        eval_every: int | None = None,
        last_eval: int = -1,
        clock: Callable[[], float] = time.monotonic,
        console=None,
    ):
        from rich.progress import BarColumn, Progress, ProgressColumn, TextColumn
        from rich.text import Text

        self.total, self.steps, self.s0 = total, done, done
        self.eval_every = eval_every or None
        self.clock, self.t0 = clock, clock()
        self.eval_seconds: list[float] = []  # the evaluations timed in this process
        self.final_done = last_eval >= total
        self.next_eval = (max(last_eval, 0) // eval_every + 1) * eval_every if eval_every else 0
        self.train_text = self.eval_text = self.activity = ""
        self.estimate: float | None = None  # seconds left at ``marked``
        self.marked, self.counted = self.t0, False
        bar = self

        class TimeLeft(ProgressColumn):
            def render(self, task) -> Text:
                return Text(bar.time_left_text(), style="progress.remaining")

        class Lines(Progress):  # the bar, then what it is doing and the scores
            def get_renderables(self):
                yield from super().get_renderables()
                for line in bar.lines():
                    yield Text.from_markup("  " + line)

        self.progress = Lines(
            TextColumn("[bold]train"),
            BarColumn(bar_width=24),
            TextColumn("{task.completed:,}/{task.total:,} steps"),
            TimeLeft(),
            console=console,
        )
        self.progress.start()
        self.task = self.progress.add_task("train", total=total, completed=done)

    def lines(self) -> list[str]:
        """The lines under the bar: the training (its speed and success, or the evaluation
        running), then the last zero-shot evaluation's success."""
        return [t for t in (self.activity or self.train_text, self.eval_text) if t]

    def update(self, steps: int, row: dict) -> None:
        self.steps = steps
        self.train_text = (
            f"{row['steps_per_s']:,} steps/s   "
            f"train success (level {row['level']}) {row['train_success']:.2f}"
        )
        self._estimate()
        self.progress.update(self.task, completed=steps)

    def evals_left(self) -> int:
        """The evaluations still due: one per ``eval_every`` up to the budget, and the last."""
        if not self.eval_every or self.final_done:
            return 0
        every = self.eval_every
        return max(0, -(-self.total // every) - self.next_eval // every) + 1

    def _estimate(self) -> None:
        """Re-estimate the time left now (after a log row or an evaluation); in between it
        counts down. The training goes at the speed of this process's steps, evaluations
        taken out; each evaluation due costs the mean of those timed."""
        now = self.clock()
        trained = now - self.t0 - sum(self.eval_seconds)
        if self.steps >= self.total:
            left = 0.0
        elif self.steps > self.s0 and trained > 0:
            left = (self.total - self.steps) * trained / (self.steps - self.s0)
        else:
            return
        due = self.evals_left()
        self.counted = not due or bool(self.eval_seconds)
        if due and self.eval_seconds:
            left += due * sum(self.eval_seconds) / len(self.eval_seconds)
        self.estimate, self.marked = left, now

    def time_left(self) -> tuple[float | None, bool]:
        """Seconds left, and whether the evaluations still due are counted in them (False:
        some are due and none has been timed yet). None: no step timed yet."""
        if self.estimate is None:
            return None, False
        return max(0.0, self.estimate - (self.clock() - self.marked)), self.counted

    def time_left_text(self) -> str:
        left, counted = self.time_left()
        if left is None:
            return "-:--:-- left"
        minutes, seconds = divmod(int(left), 60)
        hours, minutes = divmod(minutes, 60)
        text = f"{hours:d}:{minutes:02d}:{seconds:02d}"
        due = self.evals_left()
        if not counted:
            return f"{text} + {due} untimed eval{'s' * (due > 1)}"
        return f"{text} left incl. evals" if due else f"{text} left"

    @contextmanager
    def evaluating(self, families, episodes: int, steps: int | None = None):
        """While the zero-shot evaluation (at ``steps`` env steps) runs (it can take longer
        than the training before it), the bar says so instead of sitting still; it is timed."""
        text = f"evaluating {', '.join(families)}, {episodes} episodes each..."
        self.activity = f"[yellow]{text}[/yellow]"
        if steps is not None:
            self.steps = max(self.steps, steps)
            self.progress.update(self.task, completed=self.steps)
        self.progress.refresh()
        started = self.clock()
        try:
            yield
        finally:
            self.eval_seconds.append(self.clock() - started)
            self.activity = ""

    def evaluated(self, steps: int, success: dict[str, float]) -> None:
        """An evaluation at ``steps`` env steps is done: its success rate per family is shown
        (as the zero-shot score, apart from the training success)."""
        self.steps = max(self.steps, steps)
        if self.eval_every:
            self.next_eval = (steps // self.eval_every + 1) * self.eval_every
        self.final_done = steps >= self.total
        scores = " ".join(f"{family} {value:.2f}" for family, value in success.items())
        self.eval_text = f"eval success at {steps:,} steps: {scores}" if scores else ""
        self._estimate()
        self.progress.update(self.task, completed=self.steps)

    def close(self) -> None:
        self.progress.stop()
