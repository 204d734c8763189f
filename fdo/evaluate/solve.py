"""One task, one episode, from Python: ``fdo.solve(agent, task)``.

    import fdo

    agent = fdo.load("checkpoints/letterworld.pt")
    episode = fdo.solve(agent, "ltl:F (a & F b)", seed=3)
    episode.success, episode.steps, episode.optimum       # True, 9, 9
    episode.positions[:3], episode.labels[:3]            # cells (or a robot's x, y), label sets
    [(p.step, p.sequence) for p in episode.plans]         # what the planner chose, and when

The same call runs a grid agent (DQN options; greedy Q for the formula baselines) and a
Navigation agent (PPO options with the shield), on the world it was trained on or on ``env``;
``seed`` fixes the layout (and a sampled task: ``task`` may be a family such as ``"dnf"``), so
``fdo solve --checkpoint C --task T --seed S`` replays the same episode.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fdo.logic import Task
from fdo.planner import PlannerConfig


@dataclass
class Episode:
    """One solved (or failed) episode.

    ``success``: a finite task done within the world's limit, an infinite one run to the
    horizon without a violation. ``steps``; ``visits``: accepting visits (an infinite task's
    score; a finite one: 1 when done). ``optimum``: the exact fewest steps (a grid, finite
    task), the exact most visits (a grid, infinite task), the yardstick's lower bound on the
    steps (Navigation, finite) or None. ``positions``: the agent's cell (row, col) or the
    robot's world-frame (x, y) at the start and after every step; ``labels``: the set of
    propositions true after every step; ``plans``: the planner's choices
    (`fdo.planner.mpc.Plan`: step, task, sequence, value, hold); ``frames``: RGB pictures of
    every step when asked for (``frames=True``)."""

    task: str
    env: str
    seed: int
    success: bool
    steps: int
    visits: int
    infinite: bool
    optimum: int | None
    outcome: str
    positions: list[tuple] = field(default_factory=list)
    labels: list[frozenset[str]] = field(default_factory=list)
    plans: list = field(default_factory=list)
    frames: list[np.ndarray] | None = None


def load(checkpoint: str | Path, device=None):
    """The agent saved at ``checkpoint`` (any learner; `fdo.agents.load_agent`)."""
    from fdo.agents import load_agent

    return load_agent(checkpoint, device)


def solve(
    agent,
    task: str | Task,
    env: str | None = None,
    seed: int = 0,
    planner: PlannerConfig | None = None,
    frames: bool = False,
) -> Episode:
    """Run ``agent`` (an agent, or a checkpoint path) on ``task`` (task text, a family name
    such as ``"dnf"``, or a task value) for one episode in ``env`` (default: the world it was
    trained on), on the layout of ``seed``, with the planner settings ``planner`` (default:
    the ones the agent ships with). `ValueError` for a world or task the agent cannot run."""
    from fdo.evaluate.zero_shot import (
        draw_episode,
        episode_records,
        make_policy,
        propositions_of,
        resolve_world,
        run_episodes,
        task_sampler,
    )

    if isinstance(agent, str | Path):
        agent = load(agent)
    env_id = resolve_world(agent, env)
    if planner is None:
        planner = PlannerConfig.for_agent(agent)
    sample = task_sampler(task, propositions_of(agent), env_id) if isinstance(task, str) else None
    layout, formula, optimum = draw_episode(env_id, seed, sample or (lambda rng: task))
    policy = make_policy(agent, planner, env_id)
    pictures: list | None = [] if frames else None
    positions: list = []
    labels: list = []
    steps, success, history = run_episodes(
        agent, env_id, [layout], [formula], policy, frames=pictures, cells=positions,
        seeds=[seed], labels=labels,
    )  # fmt: skip
    (record,) = episode_records(agent.config, policy, [formula], [seed], [optimum], steps, success)
    return Episode(
        task=str(formula),
        env=env_id,
        seed=int(seed),
        success=record.success,
        steps=record.steps,
        visits=record.visits,
        infinite=record.infinite,
        optimum=None if optimum is None else int(optimum),
        outcome=record.outcome,
        positions=positions,
        labels=labels,
        plans=list(history[0]),
        frames=pictures,
    )


__all__ = ["Episode", "load", "solve"]
