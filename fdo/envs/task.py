"""The task MDP (docs/envs.md, "Tasks: `TaskEnv`"): a world plus a temporal-logic task, progressed
every step."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from fdo.logic import Formula, advance, is_accepted, is_open, parse_task, propositions

TaskSampler = Callable[[np.random.Generator], Formula]


class TaskEnv(gym.Wrapper):
    """Turn a world env (``info["propositions"]`` each step) into a task MDP.

    Each step advances the live task on ``L(s)`` (the propositions of the state entered; the
    task protocol, `fdo.logic.task`) and pays ``-step_cost``, plus ``success_reward``
    (``R_F``) on every *accepting visit*: the step a finite task becomes true, each completed
    round of an infinite-horizon task (``G F a & G F b``, ``F G x``). ``terminated`` when the task
    is accepted or rejected (an infinite one: only on a violation), or when the world reports
    ``info["out_of_bounds"]`` (a failure, as DeepLTL's boundary); ``truncated`` at
    ``max_episode_steps`` (default: the wrapped env's registered limit, else its world's).
    ``info["formula"]`` is the live task, ``info["accepting_visit"]`` whether this step was
    one, ``info["visits"]`` the visits so far this episode. With
    ``task_sampler`` a new task is drawn from the env's generator on each reset (after the
    layout); ``reset(options={"task": ...})`` sets one.

    Args:
        env: a world env of ``fdo.envs`` (or any env that reports ``info["propositions"]``).
        task: the task: a `Formula` (TTL), an `AutomatonTask` (LTL) or text for
            `fdo.logic.parse_task` (``"ltl:F (a & F b)"`` is LTL, other text TTL); a task naming
            a proposition the world lacks raises ``ValueError``.
        task_sampler: ``callable(rng) -> Formula`` drawing a task per episode.
        step_cost: ``c``, paid every step (0.01).
        success_reward: ``R_F``, paid when the task is satisfied (1.0).
        max_episode_steps: the time limit.
    """

    def __init__(
        self,
        env: gym.Env,
        task: Formula | str | None = None,
        task_sampler: TaskSampler | None = None,
        step_cost: float = 0.01,
        success_reward: float = 1.0,
        max_episode_steps: int | None = None,
    ) -> None:
        super().__init__(env)
        if (task is None) == (task_sampler is None):
            raise ValueError("give exactly one of task and task_sampler")
        self.task = self._task(task)
        self.task_sampler = task_sampler
        self.step_cost = float(step_cost)
        self.success_reward = float(success_reward)
        if max_episode_steps is None:
            spec_limit = env.spec.max_episode_steps if env.spec is not None else None
            world = getattr(env.unwrapped, "world", None)
            max_episode_steps = spec_limit or getattr(world, "max_episode_steps", None)
        self.max_episode_steps = max_episode_steps
        self.formula: Formula | None = self.task
        self._elapsed = 0
        self.visits = 0

    def _task(self, task):
        if task is None:
            return None
        vocabulary = getattr(self.env.unwrapped, "propositions", None)
        if isinstance(task, str):  # over every subset of them where several hold at once
            single = getattr(self.env.unwrapped, "single_label", True)
            task = parse_task(task, vocabulary, single_event=single)
        unknown = sorted(propositions(task) - set(vocabulary or propositions(task)))
        if unknown:
            raise ValueError(
                f"task {str(task)!r} names {', '.join(map(repr, unknown))}, not a proposition of "
                f"this world (its propositions: {', '.join(vocabulary)})"
            )
        return task

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        task = (options or {}).get("task")
        if task is not None:
            self.formula = self._task(task)
        elif self.task_sampler is not None:
            self.formula = self.task_sampler(self.np_random)
        else:
            self.formula = self.task
        self._elapsed = 0
        self.visits = 0
        return obs, {**info, "formula": self.formula, "accepting_visit": False, "visits": 0}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self.formula is None:
            raise RuntimeError("call reset() before step()")
        obs, _, terminated, truncated, info = self.env.step(action)
        self.formula, visit = advance(self.formula, info["propositions"])
        self._elapsed += 1
        self.visits += int(visit)
        reward = -self.step_cost + (self.success_reward if visit else 0.0)
        # a world may end an episode as a failure of its own (PointLtl2's boundary)
        failed = bool(info.get("out_of_bounds", False)) and not is_accepted(self.formula)
        terminated = terminated or failed or not is_open(self.formula)
        limit = self.max_episode_steps
        truncated = (truncated or (limit is not None and self._elapsed >= limit)) and not terminated
        more = {"formula": self.formula, "accepting_visit": bool(visit), "visits": self.visits}
        return obs, reward, terminated, truncated, {**info, **more}


def make_task_env(
    env_id: str,
    task: Formula | str | None = None,
    task_sampler: TaskSampler | None = None,
    **kwargs: Any,
) -> TaskEnv:
    """``TaskEnv(gymnasium.make(env_id), ...)``; ``env_id`` may be a preset name. Keyword
    arguments that `TaskEnv` takes go to it, the rest to the world."""
    from fdo.envs.registry import resolve_env_id

    task_keys = {"step_cost", "success_reward", "max_episode_steps"}
    task_kwargs = {k: kwargs.pop(k) for k in list(kwargs) if k in task_keys}
    if task_kwargs.get("max_episode_steps") is not None:
        kwargs["max_episode_steps"] = task_kwargs["max_episode_steps"]  # gym.make's TimeLimit
    env = gym.make(resolve_env_id(env_id), **kwargs)
    return TaskEnv(env, task=task, task_sampler=task_sampler, **task_kwargs)
