"""A training run: Algorithm 1 (``fdo.agents.train``) with what a user wants around it.

The run directory holds ``config.json`` (the full config), ``progress.csv`` and TensorBoard
events (training statistics), ``evals.csv`` (the zero-shot learning curve: x = env steps),
``checkpoint.pt`` (resumable), ``agent.pt`` (weights only, small; at every checkpoint and the end)
and, with ``snapshot_every``, ``snapshots/agent-<N>.pt`` (the weights at N env steps).
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import torch

from fdo.agents.config import FORMULA_METHODS, TrainConfig
from fdo.agents.ltl_dqn import FormulaTrainer
from fdo.agents.train import Trainer, load_trainer, save_atomic, save_trainer
from fdo.envs import resolve_env_id
from fdo.evaluate.zero_shot import evaluate, propositions_of, summarize, task_sampler
from fdo.planner.safety import calibrate_kappa

PROGRESS_FIELDS = [
    "env_steps",
    "seconds",
    "steps_per_s",
    "updates",
    "level",
    "epsilon",
    "train_success",
    "level_success",
    "q_loss",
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
    if not path.exists():
        return
    lines = path.read_text().splitlines(keepends=True)
    keep = lines[:1] + [ln for ln in lines[1:] if int(ln.split(",", 1)[0]) <= env_steps]
    path.write_text("".join(keep))


def make_trainer(config: TrainConfig) -> Trainer | FormulaTrainer:
    """Algorithm 1 for the option methods; the formula-conditioned DQN for GCN-LTL / GRU-LTL."""
    return FormulaTrainer(config) if config.method in FORMULA_METHODS else Trainer(config)


def calibrate(trainer: Trainer | FormulaTrainer) -> None:
    """Fit the planner's unsafe-action threshold to the current critic (options only)."""
    if isinstance(trainer, Trainer):
        env_id = resolve_env_id(trainer.config.env)
        trainer.agent.kappa = calibrate_kappa(trainer.agent, env_id)[0]


def evaluate_trainer(trainer: Trainer | FormulaTrainer, episodes: int) -> dict[str, dict]:
    """One summary per family of ``config.eval_tasks``, in that order."""
    calibrate(trainer)
    out = {}
    for family in trainer.config.eval_tasks:
        s = summarize(
            evaluate(
                trainer.agent,
                resolve_env_id(trainer.config.env),
                family,
                episodes,
                trainer.config.eval_seed,
            )
        )
        out[family] = s
    return out


def train(
    config: TrainConfig,
    out_dir: Path,
    resume: bool = False,
    progress: bool = True,
    log_every: int | None = None,
) -> Trainer | FormulaTrainer:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ckpt = out_dir / "checkpoint.pt"
    if resume and ckpt.exists():
        trainer = load_trainer(ckpt, config)
        for name in ("progress.csv", "evals.csv"):  # drop what was logged after the checkpoint
            _truncate(out_dir / name, trainer.stats.env_steps)
        trainer.config.save(out_dir / "config.json")  # an extended budget is recorded too
    else:
        if (out_dir / "progress.csv").exists() and not resume:
            raise FileExistsError(f"{out_dir} already holds a run; pass --resume or another --out")
        trainer = make_trainer(config)
        for family in config.eval_tasks:  # e.g. long:9 on 8 letters: fail now, not at 1st eval
            task_sampler(family, propositions_of(trainer.agent))
        config.save(out_dir / "config.json")
    torch.set_num_threads(config.threads or torch.get_num_threads())
    writer = _tensorboard(out_dir)
    c, st = config, trainer.stats
    log_every = log_every or max(c.num_envs, min(10_000, c.total_steps // 50))
    t0, s0 = time.time(), st.env_steps
    next_log = (st.env_steps // log_every + 1) * log_every
    next_eval = (st.env_steps // c.eval_every + 1) * c.eval_every
    next_ckpt = (st.env_steps // c.checkpoint_every + 1) * c.checkpoint_every
    snap = c.snapshot_every
    next_snap = (st.env_steps // snap + 1) * snap if snap else None
    bar = _Bar(c.total_steps, st.env_steps) if progress else None
    try:
        while st.env_steps < c.total_steps:
            trainer.step()
            if st.env_steps >= next_log:
                next_log += log_every
                row = _progress_row(trainer, t0, s0)
                _append(out_dir / "progress.csv", PROGRESS_FIELDS, row)
                if writer:
                    for k, v in row.items():
                        writer.add_scalar(f"train/{k}", v, st.env_steps)
                if bar:
                    bar.update(st.env_steps, row)
            if st.env_steps >= next_eval or st.env_steps >= c.total_steps:
                next_eval += c.eval_every
                for family, s in evaluate_trainer(trainer, c.eval_episodes).items():
                    _append(out_dir / "evals.csv", EVAL_FIELDS, _eval_row(st.env_steps, family, s))
                    if writer:
                        writer.add_scalar(f"eval/{family}/success", s.success[0], st.env_steps)
                        writer.add_scalar(
                            f"eval/{family}/optimality", s.optimality[0], st.env_steps
                        )
                        writer.add_scalar(
                            f"eval/{family}/return", s.episode_return[0], st.env_steps
                        )
            if st.env_steps >= next_ckpt:
                next_ckpt += c.checkpoint_every
                save_trainer(trainer, ckpt)
                save_atomic(trainer.agent.export(), out_dir / "agent.pt")
            if next_snap is not None and st.env_steps >= next_snap:
                snapshot = out_dir / "snapshots" / f"agent-{next_snap}.pt"  # Figure 9's budgets
                save_atomic(trainer.agent.export(), snapshot)
                next_snap += snap
    finally:
        if bar:
            bar.close()
        if writer:
            writer.close()
    save_trainer(trainer, ckpt)
    save_atomic(trainer.agent.export(), out_dir / "agent.pt")
    (out_dir / "curriculum.json").write_text(json.dumps(trainer.curriculum.history))
    return trainer


def _progress_row(trainer: Trainer | FormulaTrainer, t0: float, s0: int) -> dict:
    st = trainer.stats
    recent = st.recent[-200:]
    dt = max(1e-9, time.time() - t0)
    return dict(
        env_steps=st.env_steps,
        seconds=round(dt, 1),
        steps_per_s=round((st.env_steps - s0) / dt),
        updates=st.updates,
        level=trainer.curriculum.level,
        epsilon=round(trainer.epsilon(), 4),
        train_success=round(sum(s for s, _ in recent) / max(1, len(recent)), 4),
        level_success=round(trainer.curriculum.success_rate, 4),
        q_loss=round(st.q_loss, 6),
        v_loss=round(st.v_loss, 6),
        episodes=st.episodes,
        relabelled=st.relabelled,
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
    def __init__(self, total: int, done: int):
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        self.progress = Progress(
            TextColumn("[bold]train"),
            BarColumn(),
            TextColumn("{task.completed:,}/{task.total:,} steps"),
            TextColumn("{task.fields[info]}"),
            TimeRemainingColumn(),
        )
        self.progress.start()
        self.task = self.progress.add_task("train", total=total, completed=done, info="")

    def update(self, steps: int, row: dict) -> None:
        info = (
            f"{row['steps_per_s']:,} steps/s  level {row['level']}  "
            f"success {row['train_success']:.2f}"
        )
        self.progress.update(self.task, completed=steps, info=info)

    def close(self) -> None:
        self.progress.stop()
