"""Figure 10, ``fdo experiment fig10``: one option's values under different futures.

For a trained agent, a layout, a subgoal ``g`` and futures ``xi``, `option_heatmaps` evaluates
``max_a Q_g(s, a; xi)`` (and ``V(s; g xi)``) on the observation of every cell the agent could
stand on, taken from the world's exact tabular model, and beside it the exact optimum on the
same model (`fdo.envs.grid.oracle`): ``sequence_return`` of the fewest steps that complete
``g, xi[0], xi[1], ...`` in order, ``R_0`` of the subgoal recursion
``R_i(s) = min_{t in M_i} E[s, t] + R_{i+1}(t)``.

A cell's state is the agent standing there with the inventory ``held`` (Room: which keys it
carries; standing on a key means carrying it). Walls, and cells the agent cannot be in with
that inventory (not reachable from the layout's start), are NaN.

`figure10` draws a layout from a seed on which the futures matter for the exact optimum (the
nearest copy of ``g`` is not always the best one, `choose_layout`), computes the maps and writes
``fig10.png``, ``fig10.svg`` (`fdo.viz.heatmap.draw_heatmaps`) and ``fig10.json``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from fdo.agents.options.dqn.agent import DQNAgent
from fdo.envs.grid.core import BatchedGridWorld, Layout, TabularModel, reachable
from fdo.envs.grid.oracle import entry_steps, sequence_return, sequence_steps, sequence_through
from fdo.envs.grid.room import BatchedRoomWorld
from fdo.envs.labels import masks_of_indices
from fdo.envs.registry import make_batch
from fdo.evaluate.zero_shot import write_atomically
from fdo.logic import Literal
from fdo.viz.heatmap import Future, HeatMaps, draw_heatmaps, parse_future

#: The futures of the paper's Figure 10 for the option of ``a``: none, ``b``, ``b`` then ``c``.
DEFAULT_GOAL = "a"
DEFAULT_FUTURES = ("", "b", "b ; c")


def cell_states(
    world: BatchedGridWorld, model: TabularModel, held: tuple[bool, bool] = (False, False)
) -> np.ndarray:
    """``(H, W)`` state of the agent standing on each cell with inventory ``held`` (Room; in
    Letter every cell has one state), -1 where that state is a wall or cannot be reached from
    the model's start."""
    H, W = world.height, world.width
    if isinstance(world, BatchedRoomWorld):
        layout = world.get_layout(0)
        bits = np.full((H, W), int(held[0]) | int(held[1]) << 1, dtype=np.int64)
        for i, key in enumerate(layout.keys):
            if key is not None:
                bits[key] |= 1 << i  # standing on a key is holding it
        states = (np.arange(H * W).reshape(H, W)) * 4 + bits
        walls = layout.wall_array()
    else:
        if any(held):
            raise ValueError("this world has no keys to hold")
        states = np.full((H, W), -1, dtype=np.int64)
        pos = model.positions
        states[pos[:, 0], pos[:, 1]] = np.arange(model.num_states)
        walls = np.zeros((H, W), dtype=bool)
    reach = reachable(model.next_state, model.start)
    ok = ~walls & (states >= 0)
    ok[ok] = reach[states[ok]]
    return np.where(ok, states, -1)


def option_heatmaps(
    agent: DQNAgent,
    world: BatchedGridWorld,
    goal: str | Literal,
    futures: Sequence[Future | str],
    held: tuple[bool, bool] = (False, False),
) -> HeatMaps:
    """The maps of the option of ``goal`` under each future on env 0's current layout."""
    if not isinstance(agent, DQNAgent):
        raise ValueError("this agent has no options (a formula-conditioned baseline)")
    if tuple(world.observation_shape) != tuple(agent.obs_shape):
        raise ValueError(
            f"the agent sees observations {agent.obs_shape}, the world gives "
            f"{world.observation_shape}"
        )
    space = agent.space
    goal = goal if isinstance(goal, Literal) else parse_future(goal)[0]
    futures = [parse_future(f) for f in futures]
    model = world.tabular(0)
    states = cell_states(world, model, held)
    valid = states >= 0
    cell_of = states[valid]
    S = model.num_states
    entry = entry_steps(model.next_state)
    obs = model.observe(np.arange(S))
    width = 1 + max(len(f) for f in futures)
    c = agent.config
    F, (H, W) = len(futures), states.shape
    q = np.full((F, H, W), np.nan)
    v = np.full((F, H, W), np.nan) if agent.v is not None else None
    steps = np.full((F, H, W), np.nan)
    greedy = np.full((F, H, W, 2), -1, dtype=np.int64)
    optimal = np.zeros((F, H, W, H, W), dtype=bool)
    for i, future in enumerate(futures):
        seq = np.tile(space.encode((goal, *future), width), (S, 1))
        with torch.no_grad():
            q_all = agent.q_values(obs, seq).cpu().numpy()
            if v is not None:
                v[i][valid] = agent.sequence_value(obs[cell_of], seq[cell_of]).cpu().numpy()
        q[i][valid] = q_all[cell_of].max(1)
        matches = _matches(space, model, (goal, *future))
        through = sequence_through(model.next_state, matches, entry)[cell_of]  # (cells, S)
        best = through.min(axis=1)
        steps[i][valid] = best
        first = np.isfinite(best)[:, None] & (through == best[:, None])
        hit = np.zeros((len(cell_of), H, W), dtype=bool)
        rows, cols = np.nonzero(first)
        pos = model.positions[cols]
        hit[rows, pos[:, 0], pos[:, 1]] = True
        optimal[i][valid] = hit
        greedy[i][valid] = _greedy_targets(model, q_all.argmax(1), matches[0], cell_of)
    exact = sequence_return(steps, c.gamma, c.step_cost, c.reward_final)  # NaN off the cells
    return HeatMaps(
        goal, futures, tuple(held), world.get_layout(0), world.propositions, states, q, v, exact,
        steps, greedy, optimal,
    )  # fmt: skip


def _greedy_targets(
    model: TabularModel, policy: np.ndarray, reached: np.ndarray, starts: np.ndarray
) -> np.ndarray:
    """``(len(starts), 2)``: where following ``policy`` from each start first reaches a state of
    ``reached`` (-1 if it cycles first)."""
    out = np.full((len(starts), 2), -1, dtype=np.int64)
    state = starts.copy()
    live = np.ones(len(starts), dtype=bool)
    for _ in range(model.num_states):
        state = np.where(live, model.next_state[state, policy[state]], state)
        done = live & reached[state]
        out[done] = model.positions[state[done]]
        live &= ~done
        if not live.any():
            break
    return out


def _matches(space, model: TabularModel, seq: Sequence[Literal]) -> list[np.ndarray]:
    label = masks_of_indices(model.label)  # the tabular model's letter indices, as label masks
    return [space.reached(np.full(len(label), space.index(lit)), label) for lit in seq]


def layout_score(
    world: BatchedGridWorld,
    goal: Literal,
    futures: Sequence[Future],
    space,
    held: tuple[bool, bool] = (False, False),
) -> tuple[int, int]:
    """How much the futures matter on env 0's layout, by the exact model alone. For each pair of
    consecutive futures, the number of cells whose optimal copies of ``goal`` (the cells where
    an optimal completion of ``goal xi`` reaches ``goal``) under the one and the other have none
    in common (under the empty future the optimal copies are the nearest ones); in Room also
    the number of cells from which the nearest ``goal`` is further without both keys (a
    detour through a key). Returns ``(smallest of these counts, their sum)``, to be maximised
    in this order."""
    model = world.tabular(0)
    states = cell_states(world, model, held)
    s = states[states >= 0]
    nxt, entry = model.next_state, entry_steps(model.next_state)
    counts, previous = [], None
    for future in futures:
        through = sequence_through(nxt, _matches(space, model, (goal, *future)), entry)[s]
        best = through.min(axis=1, keepdims=True)
        targets = _cells(np.isfinite(best) & (through == best), model)
        if previous is not None:
            counts.append(sum(not (x & y) for x, y in zip(previous, targets, strict=True)))
        previous = targets
    if isinstance(world, BatchedRoomWorld):
        keys = cell_states(world, model, (True, True))
        both = (states >= 0) & (keys >= 0)
        reach = sequence_steps(nxt, _matches(space, model, (goal,)), entry)
        counts.append(int((reach[states[both]] > reach[keys[both]]).sum()))
    return (min(counts), sum(counts)) if counts else (0, 0)


def _cells(optimal: np.ndarray, model: TabularModel) -> list[set]:
    pos = model.positions
    return [{tuple(pos[t]) for t in np.flatnonzero(row)} for row in optimal]


def choose_layout(
    world: BatchedGridWorld,
    goal: Literal,
    futures: Sequence[Future],
    space,
    seed: int = 0,
    tries: int = 100,
    held: tuple[bool, bool] = (False, False),
) -> tuple[int, Layout]:
    """Of the first ``tries`` layouts drawn from ``seed`` (draw ``i`` from
    ``default_rng([seed, i])``) the one with the highest `layout_score` (the first on ties);
    env 0 of ``world`` is left on it. Returns ``(i, layout)``."""
    best = ((-1, -1), 0, None)
    for i in range(tries):
        layout = world.generate_layout(np.random.default_rng([seed, i]))
        world.reset(layouts=[layout] * world.num_envs)
        score = layout_score(world, goal, futures, space, held)
        if score > best[0]:
            best = (score, i, layout)
    world.reset(layouts=[best[2]] * world.num_envs)
    return best[1], best[2]


# ------------------------------------------------------------------ fdo experiment fig10


def figure10(
    agent: DQNAgent,
    out_dir: Path,
    seed: int = 0,
    goal: str = DEFAULT_GOAL,
    futures: Sequence[str] = DEFAULT_FUTURES,
    held: tuple[bool, bool] = (False, False),
    tries: int = 100,
    checkpoint: str | None = None,
) -> list[Path]:
    """Figure 10 for ``agent`` on its own world: a layout chosen by `choose_layout` from
    ``seed``, the maps of ``goal`` under ``futures``; writes ``fig10.png``, ``fig10.svg`` and
    ``fig10.json`` into ``out_dir`` and returns their paths."""
    if not isinstance(agent, DQNAgent):
        raise ValueError("this agent has no options (a formula-conditioned baseline)")
    env = agent.config.env
    world = make_batch(env, 1)
    goal_lit = parse_future(goal)[0]
    parsed = [parse_future(f) for f in futures]
    for lit in (goal_lit, *(x for f in parsed for x in f)):
        agent.space.index(lit)  # names a proposition of this world, or says which it has
    draw, _ = choose_layout(world, goal_lit, parsed, agent.space, seed, tries, held)
    maps = option_heatmaps(agent, world, goal_lit, parsed, held)
    out_dir = Path(out_dir)
    title = f"option {goal} in {env} (seed {seed}, layout draw {draw}): values under futures ξ"
    written = draw_heatmaps(maps, out_dir / "fig10", exact=True, title=title)
    data = {
        "checkpoint": checkpoint,
        "env": env,
        "method": agent.config.method,
        "seed": seed,
        "layout_draw": draw,
        "gamma": agent.config.gamma,
        "step_cost": agent.config.step_cost,
        "reward_final": agent.config.reward_final,
        **maps.to_json(),
    }
    path = out_dir / "fig10.json"
    write_atomically(path, json.dumps(data, indent=1, ensure_ascii=False) + "\n")
    return [*written, path]


__all__ = [
    "DEFAULT_FUTURES",
    "DEFAULT_GOAL",
    "cell_states",
    "choose_layout",
    "figure10",
    "layout_score",
    "option_heatmaps",
]
