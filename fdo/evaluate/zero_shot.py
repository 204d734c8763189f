"""Zero-shot evaluation: unseen DNF / Recursive tasks (A.3) or long-horizon DNF tasks (A.6,
``long:D``) on fresh layouts, run by the MPC option planner (or, for the GCN-LTL / GRU-LTL
baselines, their formula-conditioned policy: greedy Q on the grids, the Gaussian actor in a
continuous world), each episode scored against the exact optimum (``fdo.envs.grid.oracle``; in a
continuous world, against the yardstick's lower bound, `yardstick_steps`).

Every episode has its own seed, from which both its layout and (for sampled families) its task
are drawn, so any single episode can be replayed with ``fdo solve --seed``, or straight from the
``fdo eval --json`` file, which records the settings it ran with (``fdo solve --replay``). A
drawn (layout, task) pair that no agent could finish within the episode limit (the oracle says
so) is redrawn: such episodes would measure the layout generator, not the agent.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fdo.agents.formula.agent import FormulaAgent, FormulaPolicy
from fdo.agents.formula.ppo_agent import FormulaGaussianPolicy, FormulaPPOAgent
from fdo.agents.options.dqn.agent import DQNAgent
from fdo.agents.options.ppo.agent import PPOAgent
from fdo.envs import ExactWorld, make_batch, resolve_env_id, single_label
from fdo.envs.grid.oracle import optimal_steps, optimal_visits
from fdo.envs.labels import symbols_of
from fdo.evaluate.records import (  # noqa: F401  (re-exported: where they were)
    EpisodeRecord,
    Summary,
    load_records,
    mean_ci,
    summarize,
    write_atomically,
    write_records,
)
from fdo.logic import (
    AutomatonTask,
    Conjunction,
    Formula,
    Literal,
    decompose,
    family_sampler,
    is_accepted,
    is_family,
    is_infinite,
    is_ltl,
    is_open,
    is_rejected,
    parse_task,
    propositions,
)
from fdo.logic.ltl.syntax import atoms
from fdo.logic.ltl.tasks import ltl_of
from fdo.planner import OptionPlanner, PlannerConfig
from fdo.planner.continuous import ContinuousOptionPlanner


def task_sampler(
    tasks: str, props: tuple[str, ...], world: str | None = None
) -> Callable[[np.random.Generator], Formula]:
    """A task family, 'dnf', 'recursive', 'long:D', an LTL family or set
    (``fdo.logic.family_sampler``), or a task in text (TTL, or LTL after ``ltl:``) over the
    propositions ``props`` of the world ``world`` (named in errors; LTL is read with the
    world's ``single_label``, `fdo.envs.single_label`).
    Checked now, so that errors surface early: a malformed family, a ``long:D`` deeper than the
    propositions or a formula naming a symbol the world does not have raises ``ValueError``, a
    formula that does not parse ``FormulaError``."""
    single = single_label(world) if world is not None else True
    if is_family(tasks):
        draw = family_sampler(tasks, single_event=single)
        draw(np.random.default_rng(0), props)  # raises if the vocabulary cannot carry it
        return lambda rng: draw(rng, props)
    if is_ltl(tasks):  # names checked before the automaton is built over the world's events
        mentioned = atoms(ltl_of(tasks))
        if not mentioned <= set(props):
            _unknown(tasks, mentioned, props, world)
    formula = parse_task(tasks, props, single_event=single)
    if not is_open(formula):
        why = "holds before any step" if is_accepted(formula) else "can never be satisfied"
        raise ValueError(f"task {tasks!r} {why}: nothing to evaluate")
    _unknown(tasks, propositions(formula), props, world)
    return lambda rng: formula


def _unknown(tasks: str, mentioned, props, world: str | None) -> None:
    unknown = sorted(set(mentioned) - set(props))
    if unknown:
        names = ", ".join(repr(u) for u in unknown)
        where = world or "this world"
        raise ValueError(
            f"task {tasks!r} names {names}, not a proposition of {where} "
            f"(its propositions: {', '.join(props)})"
        )


class UnsolvableTask(RuntimeError):
    """No drawn layout lets the task be done within the episode limit."""


def episode_seed(seed: int, index: int) -> int:
    return int(np.random.default_rng([seed, index]).integers(2**31 - 1))


def draw_episode(env_id: str, episode_seed_: int, sample: Callable, max_tries: int = 50):
    """The layout, task and optimum of one episode, redrawn until the task is solvable. In a
    continuous world the "optimum" is the yardstick's lower bound on the steps
    (`yardstick_steps`), and solvable means that bound is within the episode limit. An
    infinite-horizon task's optimum is the most accepting visits within the horizon (the
    oracle's, `optimal_visits`; None in a continuous world), solvable when it is above 0. A
    world with neither (your own Gymnasium env: no ``step_lower_bound``) has no optimum (None),
    and every task counts as solvable."""
    world = make_batch(env_id, 1)
    rng = np.random.default_rng(episode_seed_)
    for attempt in range(max_tries):
        world.reset(seed=episode_seed_ if attempt == 0 else int(rng.integers(2**31 - 1)))
        formula = sample(rng)
        if not is_open(formula):
            continue
        if is_infinite(formula):
            if not isinstance(world, ExactWorld):
                return world.get_layout(0), formula, None
            best = optimal_visits(world.tabular(0), formula, world.max_episode_steps)
            if best > 0:
                return world.get_layout(0), formula, best
            continue
        if isinstance(world, ExactWorld):
            steps = optimal_steps(world.tabular(0), formula, world.max_episode_steps).steps
        elif not hasattr(world, "step_lower_bound"):
            return world.get_layout(0), formula, None
        else:
            steps = yardstick_steps(world, formula)
        if steps is not None and steps <= world.max_episode_steps:
            return world.get_layout(0), formula, steps
    raise UnsolvableTask(
        f"no layout of {max_tries} drawn (episode seed {episode_seed_}) lets the task "
        f"{str(formula)!r} be done within {world.max_episode_steps} steps"
    )


def yardstick_steps(world, formula: Formula) -> int | None:
    """A lower bound on the steps of ``formula`` in world 0 (the world's ``step_lower_bound``,
    in Navigation the yardstick) over its subgoal sequences (a negated literal ``!a`` reaches
    any zone of another colour); None if no sequence can be met."""
    props = world.propositions

    def colours(lit: Literal | Conjunction) -> tuple:
        if isinstance(lit, Conjunction):
            return (frozenset(lit.names),)  # all of them at once
        return tuple(p for p in props if p != lit.name) if lit.negated else (lit.name,)

    if isinstance(formula, AutomatonTask) and not formula.automaton.single_event:
        # where a step holds several propositions: every simple path of the automaton (each
        # accepting trace meets one in order), each step met by any of its minimal events
        seqs = [
            [(*sorted(ra.reach), *ra.sets) for ra in path if ra.empty != "reach"]
            for path in formula.automaton.reach_avoid(formula.state, limit=4096)
        ]
        return world.step_lower_bound(seqs, b=0)
    seqs = [[colours(lit) for lit in seq] for seq in decompose(formula) if seq]
    if not seqs:
        return None
    return world.step_lower_bound(seqs, b=0)


AnyAgent = DQNAgent | FormulaAgent | PPOAgent | FormulaPPOAgent

GAUSSIAN_SETTINGS = frozenset({"stochastic", "seed"})
"""The planner settings a continuous formula agent takes: sample its Gaussian or act with its
mean, and the seed mixed into each episode's generator."""


def make_policy(
    agent: AnyAgent,
    planner: PlannerConfig | None = None,
    env_id: str | None = None,
):
    """How an agent executes tasks: the MPC option planner (Algorithm 2) with the settings
    ``planner`` (None: ``PlannerConfig()``) for option agents (in the continuous world
    ``env_id``, its continuous form), greedy Q(s, a; task) for the formula-conditioned
    baselines on the grids, which have no planner to set, and pi(a | s; task) for them in a
    continuous world (of the settings, only ``stochastic`` and ``seed``)."""
    planner = PlannerConfig() if planner is None else planner
    executor = getattr(agent, "EXECUTOR", None)  # the agent says how it executes tasks
    if executor == "formula-gaussian":
        changed = set(planner.changes()) - GAUSSIAN_SETTINGS
        if changed:
            raise ValueError(
                f"planner settings ({', '.join(sorted(changed))}) need an option agent; "
                f"{agent.config.method} executes tasks with its Gaussian pi(a | s; task) "
                f"(it takes only {', '.join(sorted(GAUSSIAN_SETTINGS))})"
            )
        return FormulaGaussianPolicy(agent, planner.stochastic, planner.seed)
    if executor == "continuous-options":
        planner.check_agent(agent)
        return ContinuousOptionPlanner(agent, env_id or resolve_env_id(agent.config.env), planner)
    if executor == "formula-q":
        if planner != PlannerConfig():
            changed = ", ".join(sorted(planner.changes()))
            raise ValueError(
                f"planner settings ({changed}) need an option agent; "
                f"{agent.config.method} executes tasks with its greedy Q(s, a; task)"
            )
        return FormulaPolicy(agent)
    if executor == "options":
        return OptionPlanner(agent, planner)
    raise TypeError(f"{type(agent).__name__} does not say how it executes tasks (EXECUTOR)")


def check_world(agent: AnyAgent, env_id: str, name: str = "the agent") -> None:
    """Refuse (``ValueError``) a world whose observations, actions or propositions are not the
    ones the agent (called ``name`` in the message, e.g. its checkpoint) was trained on, naming
    both worlds: the critics would read another picture and the subgoals other letters."""
    world = make_batch(env_id, 1)
    mine = (tuple(agent.obs_shape), int(agent.n_actions), tuple(propositions_of(agent)))
    n_actions = getattr(world, "n_actions", None) or world.action_space.shape[0]
    theirs = (tuple(world.observation_shape), int(n_actions), tuple(world.propositions))
    if mine == theirs:
        return
    try:
        trained = resolve_env_id(agent.config.env)
    except ValueError:
        trained = agent.config.env

    def says(shape, actions, props) -> str:
        return (
            f"observations {'x'.join(map(str, shape))}, {actions} actions, "
            f"propositions {', '.join(props)}"
        )

    raise ValueError(
        f"{name} was trained on {trained} ({says(*mine)}) and cannot act in "
        f"{env_id} ({says(*theirs)})"
    )


def resolve_world(agent: AnyAgent, env: str | None = None, name: str = "the agent") -> str:
    """The registered id of the world to run ``agent`` in (default: the one it was trained on),
    checked against the agent (``check_world``)."""
    env_id = resolve_env_id(env or agent.config.env)
    check_world(agent, env_id, name)
    return env_id


def propositions_of(agent: AnyAgent) -> tuple[str, ...]:
    return agent.propositions if agent.config.is_formula else agent.space.propositions


def run_episodes(
    agent: AnyAgent,
    env_id: str,
    layouts: list,
    formulas: list[Formula],
    planner: OptionPlanner | FormulaPolicy | FormulaGaussianPolicy | None = None,
    frames: list | None = None,
    cells: list | None = None,
    seeds: list[int] | None = None,
    labels: list | None = None,
):
    """Run one episode per (layout, formula) in a batch; returns (steps, success, plans).

    ``frames`` / ``cells`` / ``labels``, if given, collect episode 0's pictures, positions (a
    grid's agent cell, a robot's world-frame x, y) and the sets of propositions true after each
    step; ``seeds`` are the episodes' own seeds, for the policy's random draws."""
    check_world(agent, env_id)
    if agent.config.is_formula and not all(isinstance(f, Formula) for f in formulas):
        raise ValueError(
            f"{agent.config.method} reads TTL formulas; LTL tasks need an option agent (fdo, "
            "option), whose planner runs the task's automaton"
        )
    world = make_batch(env_id, len(layouts))
    obs = world.reset(layouts=layouts)
    planner = planner or make_policy(agent, env_id=env_id)
    planner.reset(formulas, seeds)
    failed = getattr(world, "failed", None)  # a bounded continuous world's out-of-bounds
    n = len(layouts)
    steps = np.zeros(n, dtype=np.int64)
    if frames is not None:
        frames.append(world.render_rgb(0))
    if cells is not None:
        cells.append(_position(world))
    for _ in range(world.max_episode_steps):
        live = ~planner.done
        if not live.any():
            break
        actions = planner.act(obs)
        obs, step_labels = world.step(actions)
        planner.observe(step_labels)
        if failed is not None:
            planner.fail(failed() & live & ~planner.done)
        steps[live] += 1
        if frames is not None and live[0]:
            frames.append(world.render_rgb(0))
        if cells is not None and live[0]:
            cells.append(_position(world))
        if labels is not None and live[0]:
            labels.append(symbols_of(step_labels[0], tuple(world.propositions)))
    # a finite task succeeds when accepted; an infinite one when it ran without a violation
    success = np.array(
        [
            is_open(f) if is_infinite(t) else is_accepted(f)
            for t, f in zip(formulas, planner.formulas)
        ]
    )
    return steps, success, planner.history


def _position(world) -> tuple:
    """Env 0's position: a grid's agent cell (row, col), a robot's world-frame (x, y), or for a
    world with neither (your own Gymnasium env) its observation."""
    if hasattr(world, "agent_cell"):
        return tuple(int(v) for v in world.agent_cell(0))
    if not hasattr(world, "robot_xy"):
        return tuple(float(v) for v in world.observe()[0])
    return tuple(float(v) for v in world.robot_xy()[0])


def evaluate(
    agent: AnyAgent,
    env_id: str,
    tasks: str = "dnf",
    episodes: int = 100,
    seed: int = 0,
    batch: int = 100,
    planner: PlannerConfig | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[EpisodeRecord]:
    """``episodes`` episodes of ``tasks`` (a family or a formula, ``task_sampler``) in
    ``env_id``, each drawn from its own seed of the evaluation ``seed``, run in batches of
    ``batch`` with the planner settings ``planner`` (None: ``PlannerConfig()``, Algorithm 2's
    planner; ``PlannerConfig.for_agent`` gives the agent's stored ones). ``progress`` is called
    with the number of episodes finished after each batch. A KeyboardInterrupt becomes
    `EvaluationInterrupted`, which carries the records of the batches finished before it."""
    check_world(agent, env_id)
    sample = task_sampler(tasks, propositions_of(agent), env_id)
    make_policy(agent, planner, env_id)  # refuse settings the agent cannot take before drawing
    records: list[EpisodeRecord] = []
    try:
        for start in range(0, episodes, batch):
            _evaluate_batch(agent, env_id, sample, seed, range(start, min(episodes, start + batch)),
                            planner, records)  # fmt: skip
            if progress is not None:
                progress(len(records))
    except KeyboardInterrupt:
        raise EvaluationInterrupted(records) from None
    return records


class EvaluationInterrupted(KeyboardInterrupt):
    """Ctrl-C during `evaluate`: ``records`` holds the episodes of the batches finished."""

    def __init__(self, records: list[EpisodeRecord]):
        super().__init__(f"interrupted after {len(records)} episodes")
        self.records = records


def _evaluate_batch(agent, env_id, sample, seed, idx, planner, records) -> None:
    """One batch of `evaluate`'s episodes, appended to ``records``."""
    c = agent.config
    seeds = [episode_seed(seed, i) for i in idx]
    drawn = [draw_episode(env_id, s, sample) for s in seeds]
    layouts = [d[0] for d in drawn]
    formulas = [d[1] for d in drawn]
    policy = make_policy(agent, planner, env_id)
    steps, success, _ = run_episodes(agent, env_id, layouts, formulas, policy, seeds=seeds)
    records += episode_records(c, policy, formulas, seeds, [d[2] for d in drawn], steps, success)


def episode_records(config, policy, formulas, seeds, optima, steps, success) -> list[EpisodeRecord]:
    """The records of episodes `run_episodes` ran with ``policy``: a finite task's success,
    steps and outcome (success / falsified / timeout), an infinite one's accepting visits and
    outcome (horizon / violated); the return as the critics are trained (-c per step, R_F per
    accepting visit)."""
    visits = getattr(policy, "visits", None)
    if visits is None:  # a formula baseline: one visit where a task is done
        visits = np.asarray(success, dtype=np.int64)
    out = []
    for i, (s, formula, opt, n, ok) in enumerate(zip(seeds, formulas, optima, steps, success)):
        ret = float(-config.step_cost * int(n) + config.reward_final * int(visits[i]))
        if is_infinite(formula):
            outcome = "horizon" if ok else "violated"
            out.append(EpisodeRecord(str(formula), int(s), bool(ok), int(n), None, ret, outcome,
                                     int(visits[i]), opt, True))  # fmt: skip
            continue
        outcome = "success" if ok else "falsified" if is_rejected(policy.formulas[i]) else "timeout"
        optimum = None if opt is None else int(opt)
        out.append(EpisodeRecord(str(formula), int(s), bool(ok), int(n), optimum, ret, outcome,
                                 int(ok)))  # fmt: skip
    return out


def file_digest(path: str | Path) -> str | None:
    """The SHA-256 of a file (None if it cannot be read), cached by path, size and mtime."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return _digest(str(path), st.st_size, st.st_mtime_ns)


@functools.lru_cache(maxsize=64)
def _digest(path: str, size: int, mtime: int) -> str | None:
    try:
        digest = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
        return digest.hexdigest()
    except OSError:
        return None


def eval_settings(
    agent: AnyAgent,
    checkpoint: str | Path | None,
    env_id: str,
    tasks: str,
    episodes: int,
    seed: int,
    planner: PlannerConfig | None,
) -> dict:
    """What an evaluation ran with, recorded beside its episodes (``write_records``), so that any
    episode replays without retyping flags (``fdo solve --replay``); the checkpoint's SHA-256
    tells another agent written to the same path apart (a results table reads back only files
    of the same agent, `fdo.evaluate.tables`)."""
    from fdo import __version__

    return {
        "checkpoint": None if checkpoint is None else str(checkpoint),
        "checkpoint_sha256": None if checkpoint is None else file_digest(checkpoint),
        "method": agent.config.method,
        "env": env_id,
        "tasks": tasks,
        "episodes": episodes,
        "seed": seed,
        "planner": None
        if getattr(agent, "EXECUTOR", None) == "formula-q"
        else (planner or PlannerConfig()).to_dict(),
        "fdo": __version__,
    }
