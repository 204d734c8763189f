"""Heat maps of one option's value over the grid under different futures (paper Figure 10).

For a trained agent, a layout, a subgoal ``g`` and futures ``xi``, every cell the agent could
stand on gets ``max_a Q_g(s, a; xi)`` (and, for agents with a multi-step value, ``V(s; g xi)``),
evaluated on the observation of that cell from the world's exact tabular model. Beside the
learned values sits the exact optimum of the same quantity, computed on the same model: the
discounted return of completing ``g, xi[0], xi[1], ...`` in order by the fewest steps (reward
``-c`` per step and ``R_F`` on the last subgoal, as the critic is trained), so that a picture
can be read against what it should look like.

A cell's state is the agent standing there with the inventory ``held`` (Room: which keys it
carries; standing on a key means carrying it). Walls, and cells the agent cannot be in with
that inventory (not reachable from the layout's start), are NaN.

`figure10` is what ``fdo experiment fig10`` runs: it draws a layout from a seed on which the
futures matter for the exact optimum (the nearest copy of ``g`` is not always the best one),
computes the maps and writes ``fig10.png``, ``fig10.svg`` and ``fig10.json``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from fdo.agents.agent import Agent
from fdo.envs.core import KEY_COLOURS, BatchedGridWorld, Layout, TabularModel, reachable
from fdo.envs.registry import make_batch
from fdo.envs.room import BatchedRoomWorld
from fdo.logic import Literal

Future = tuple[Literal, ...]

#: The futures of the paper's Figure 10 for the option of ``a``: none, ``b``, ``b`` then ``c``.
DEFAULT_GOAL = "a"
DEFAULT_FUTURES = ("", "b", "b ; c")


def parse_future(text: str | Sequence[str | Literal]) -> Future:
    """``"b ; c"`` (or ``["b", "c"]``) -> ``(Literal("b"), Literal("c"))``; ``""`` -> ``()``."""
    items = [t.strip() for t in text.split(";")] if isinstance(text, str) else list(text)
    out = []
    for item in items:
        if isinstance(item, Literal):
            out.append(item)
        elif item:
            out.append(Literal(item.lstrip("!"), negated=item.startswith("!")))
    return tuple(out)


def future_name(future: Future) -> str:
    return " ; ".join(str(lit) for lit in future) if future else "∅"


# ------------------------------------------------------------------ the exact model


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


def steps_to(
    next_state: np.ndarray, targets: np.ndarray, exit_cost: np.ndarray | None = None
) -> np.ndarray:
    """``(S,)``: the fewest steps (at least one) from every state until it enters a state of
    ``targets``, plus ``exit_cost`` of the state it enters first (default 0); inf if never."""
    exit_cost = np.zeros(len(next_state)) if exit_cost is None else exit_cost
    ahead = np.where(targets[next_state], exit_cost[next_state], np.inf)  # (S, A)
    d = np.full(len(next_state), np.inf)
    while True:
        new = 1 + np.minimum(ahead, d[next_state]).min(axis=1)
        if np.array_equal(new, d):
            return d
        d = new


def sequence_steps(next_state: np.ndarray, matches: Sequence[np.ndarray]) -> np.ndarray:
    """``(S,)``: the fewest steps from every state that reach the subgoals in order
    (``matches[i]``: the states where subgoal ``i`` is reached); inf if impossible."""
    rest = np.zeros(len(next_state))
    for match in reversed(matches):
        rest = steps_to(next_state, match, rest)
    return rest


def sequence_through(next_state: np.ndarray, matches: Sequence[np.ndarray]) -> np.ndarray:
    """``(S, S)``: the fewest steps from state ``s`` that reach the subgoals in order when
    subgoal 0 is reached on entering state ``t``; inf where ``t`` does not reach subgoal 0 or
    the rest cannot follow. The minimum over ``t`` is `sequence_steps`."""
    S = len(next_state)
    rest = sequence_steps(next_state, matches[1:])
    out = np.full((S, S), np.inf)
    for t in np.flatnonzero(matches[0]):
        if np.isfinite(rest[t]):
            out[:, t] = steps_to(next_state, np.arange(S) == t) + rest[t]
    return out


def sequence_return(steps: np.ndarray, gamma: float, step_cost: float, reward_final: float):
    """The discounted return of finishing in ``steps`` steps: ``-c`` on each, ``R_F`` on the
    last (NaN where impossible)."""
    steps = np.asarray(steps, dtype=float)
    finite = np.isfinite(steps)
    t = np.where(finite, steps, 1.0)
    disc = (1 - gamma**t) / (1 - gamma) if gamma < 1 else t
    value = -step_cost * disc + gamma ** (t - 1) * reward_final
    return np.where(finite, value, np.nan)


# ------------------------------------------------------------------ the maps


@dataclass
class HeatMaps:
    """The maps of one option on one layout: arrays ``(len(futures), H, W)``, NaN off the
    cells the agent can stand on."""

    goal: Literal
    futures: list[Future]
    held: tuple[bool, bool]
    layout: Layout
    propositions: tuple[str, ...]
    states: np.ndarray
    """``(H, W)`` state of each cell (-1: none), see `cell_states`."""
    q: np.ndarray
    """``max_a Q_g(s, a; xi)`` of the agent."""
    v: np.ndarray | None
    """``V(s; g xi)`` of the agent (None without a multi-step value)."""
    exact: np.ndarray
    """The exact optimum of ``max_a Q_g(s, a; xi)`` (see the module's docstring)."""
    steps: np.ndarray
    """The fewest steps that complete ``g xi`` (inf: impossible)."""
    greedy: np.ndarray
    """``(len(futures), H, W, 2)``: the cell where the greedy option (``argmax_a Q_g(.; xi)``,
    followed in the exact model) first reaches ``g`` from each cell; -1 where it never does."""
    optimal: np.ndarray
    """``(len(futures), H, W, H, W)`` bool: the cells where an optimal completion of ``g xi``
    from each cell first reaches ``g``."""

    def shares(self, f: int) -> dict[tuple[int, int], tuple[float, float]]:
        """For future ``f``, every cell where ``g`` is reached -> (share of the cells from which
        the greedy option reaches it first, share from which an optimal completion does; ties
        split evenly)."""
        valid = self.states >= 0
        n = max(int(valid.sum()), 1)
        greedy = self.greedy[f][valid]
        optimal = self.optimal[f][valid].astype(float)  # (cells, H, W)
        weight = optimal.sum(axis=(1, 2), keepdims=True)
        optimal = (optimal / np.where(weight > 0, weight, 1)).sum(0) / n
        cells = {tuple(map(int, c)) for c in greedy if c[0] >= 0}
        cells |= {(int(r), int(c)) for r, c in zip(*np.nonzero(optimal > 0), strict=True)}
        return {
            cell: (float((greedy == cell).all(1).sum()) / n, float(optimal[cell]))
            for cell in sorted(cells)
        }

    def agreement(self, f: int) -> float:
        """Share of the cells from which the greedy option reaches an optimal copy of ``g``."""
        valid = np.argwhere(self.states >= 0)
        hits = [
            self.greedy[f][y, x, 0] >= 0 and self.optimal[f][y, x][tuple(self.greedy[f][y, x])]
            for y, x in valid
        ]
        return float(np.mean(hits)) if hits else float("nan")

    def to_json(self) -> dict:
        def grid(a):
            return [[None if not np.isfinite(x) else round(float(x), 4) for x in row] for row in a]

        def cells(f):
            greedy = self.greedy[f]
            return [[None if t[0] < 0 else [int(t[0]), int(t[1])] for t in row] for row in greedy]

        return {
            "goal": str(self.goal),
            "futures": [future_name(f) for f in self.futures],
            "held": {c: bool(h) for c, h in zip(KEY_COLOURS, self.held, strict=True)},
            "layout": layout_text(self.layout, self.propositions),
            "q": [grid(m) for m in self.q],
            "v": None if self.v is None else [grid(m) for m in self.v],
            "exact": [grid(m) for m in self.exact],
            "steps": [grid(m) for m in self.steps],
            "greedy_target": [cells(f) for f in range(len(self.futures))],
            "targets": [
                {
                    "agreement": round(self.agreement(f), 4),
                    "copies": [
                        {"cell": list(cell), "greedy": round(g, 4), "optimal": round(o, 4)}
                        for cell, (g, o) in self.shares(f).items()
                    ],
                }
                for f in range(len(self.futures))
            ],
        }


def option_heatmaps(
    agent: Agent,
    world: BatchedGridWorld,
    goal: str | Literal,
    futures: Sequence[Future | str],
    held: tuple[bool, bool] = (False, False),
) -> HeatMaps:
    """The maps of the option of ``goal`` under each future on env 0's current layout."""
    if not isinstance(agent, Agent):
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
            q_all = agent.q_values(obs, seq).numpy()
            if v is not None:
                v[i][valid] = agent.sequence_value(obs[cell_of], seq[cell_of]).numpy()
        q[i][valid] = q_all[cell_of].max(1)
        matches = _matches(space, model, (goal, *future))
        through = sequence_through(model.next_state, matches)[cell_of]  # (cells, S)
        best = through.min(axis=1)
        steps[i][valid] = best
        first = np.isfinite(best)[:, None] & (through == best[:, None])
        hit = np.zeros((len(cell_of), H, W), dtype=bool)
        rows, cols = np.nonzero(first)
        pos = model.positions[cols]
        hit[rows, pos[:, 0], pos[:, 1]] = True
        optimal[i][valid] = hit
        greedy[i][valid] = _greedy_targets(model, q_all.argmax(1), matches[0], cell_of)
    exact = sequence_return(steps, c.gamma, c.step_cost, c.reward_final)
    exact[~np.isfinite(steps)] = np.nan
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
    label = model.label.astype(np.int64)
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
    nxt = model.next_state
    counts, previous = [], None
    for future in futures:
        through = sequence_through(nxt, _matches(space, model, (goal, *future)))[s]
        best = through.min(axis=1, keepdims=True)
        targets = _cells(np.isfinite(best) & (through == best), model)
        if previous is not None:
            counts.append(sum(not (x & y) for x, y in zip(previous, targets, strict=True)))
        previous = targets
    if isinstance(world, BatchedRoomWorld):
        keys = cell_states(world, model, (True, True))
        both = (states >= 0) & (keys >= 0)
        reach = sequence_steps(nxt, _matches(space, model, (goal,)))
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


def layout_text(layout: Layout, propositions: Sequence[str]) -> list[str]:
    """The layout as `Layout.from_text` rows without the agent."""
    letters, walls = layout.letter_array(), layout.wall_array()
    rows = []
    for r in range(letters.shape[0]):
        row = ""
        for c in range(letters.shape[1]):
            ch = "#" if walls[r, c] else "."
            if letters[r, c] >= 0:
                ch = propositions[letters[r, c]][0]
            for i, (kc, lc) in enumerate((("$", "G"), ("%", "Y"))):
                ch = kc if layout.keys[i] == (r, c) else lc if layout.locks[i] == (r, c) else ch
            row += ch
        rows.append(row)
    return rows


# ------------------------------------------------------------------ drawing

_KEY_FACE = ("#2ca02c", "#e6be14")
_WALL = "#3a3a3a"


def draw_heatmaps(
    maps: HeatMaps, stem: Path, exact: bool = True, value: bool = False, title: str | None = None
) -> list[Path]:
    """A panel per future: the agent's ``max_a Q`` (top row), optionally its ``V`` and the exact
    optimum (further rows), one shared colour scale; letters drawn on top, walls dark, keys and
    locks in their colours. Writes ``stem.png`` and ``stem.svg``."""
    from matplotlib import colormaps
    from matplotlib import patheffects as pe
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    g = str(maps.goal)
    rows = [(rf"agent: $\max_a Q_{{{g}}}(s, a; \xi)$", maps.q, 0)]
    if value and maps.v is not None:
        rows.append((rf"agent: $V(s; {g} ; \xi)$", maps.v, None))
    if exact:
        rows.append((rf"exact optimum of $\max_a Q_{{{g}}}$", maps.exact, 1))
    arrays = np.stack([a for _, a, _ in rows])
    finite = arrays[np.isfinite(arrays)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    cmap = colormaps["viridis"].with_extremes(bad="#d9d9d9")  # cells the agent cannot be in
    F = len(maps.futures)
    H, W = maps.states.shape
    fig = Figure(figsize=(2.9 * F + 1.2, 2.9 * len(rows) + 0.8), layout="constrained")
    axes = fig.subplots(len(rows), F, squeeze=False)
    layout = maps.layout
    letters, walls = layout.letter_array(), layout.wall_array()
    outline = [pe.withStroke(linewidth=2.5, foreground="white")]
    shares = [maps.shares(f) for f in range(F)]
    image = None
    for r, (label, array, share) in enumerate(rows):
        for f, future in enumerate(maps.futures):
            ax = axes[r][f]
            heat = ax.imshow(
                np.ma.masked_invalid(array[f]), cmap=cmap, vmin=vmin, vmax=vmax,
                interpolation="nearest",
            )  # fmt: skip
            image = image or heat
            if walls.any():
                ax.imshow(
                    np.ma.masked_where(~walls, walls), cmap=ListedColormap([_WALL]),
                    interpolation="nearest",
                )  # fmt: skip
            ax.set_xticks(np.arange(-0.5, W, 1), minor=True)
            ax.set_yticks(np.arange(-0.5, H, 1), minor=True)
            ax.grid(which="minor", color="white", linewidth=0.4, alpha=0.5)
            ax.tick_params(which="both", length=0, labelbottom=False, labelleft=False)
            for y, x in zip(*np.nonzero(letters >= 0), strict=True):
                name = maps.propositions[letters[y, x]]
                is_goal = name == g
                ax.text(
                    x, y - (0.12 if is_goal and share is not None else 0), name, ha="center",
                    va="center", color="black", fontsize=13 if is_goal else 10,
                    fontweight="bold" if is_goal else "normal", path_effects=outline,
                )  # fmt: skip
                if is_goal and share is not None:
                    part = shares[f].get((int(y), int(x)), (0.0, 0.0))[share]
                    ax.text(
                        x, y + 0.32, f"{100 * part:.0f}%", ha="center", va="center", fontsize=7,
                        color="black", path_effects=outline,
                    )  # fmt: skip
            for i in range(2):
                if layout.locks[i] is not None:
                    y, x = layout.locks[i]
                    ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color=_KEY_FACE[i]))
                    ax.text(x, y, "lock", ha="center", va="center", fontsize=6)
                if layout.keys[i] is not None:
                    y, x = layout.keys[i]
                    ax.add_patch(Circle((x, y), 0.22, facecolor=_KEY_FACE[i], edgecolor="black"))
            if r == 0:
                ax.set_title(f"ξ = {future_name(future)}")
            if f == 0:
                ax.set_ylabel(label, fontsize=9)
    fig.colorbar(image, ax=axes, shrink=0.85, label="value")
    held = [c for c, h in zip(KEY_COLOURS, maps.held, strict=True) if h]
    fig.suptitle(
        title or f"option {g}" + (f", holding the {' and '.join(held)} key" if held else ""),
        fontsize=11,
    )
    fig.text(
        0.5, 0.0, f"% under each {g}: share of the cells from which the greedy option (agent rows) "
        f"/ an optimal completion (exact row) reaches that {g} first"
        + ("; dark: walls" if walls.any() else "")
        + ("; light grey: cells the agent cannot be in" if (maps.states < 0).any() else ""),
        ha="center", va="bottom", fontsize=8, wrap=True,
    )  # fmt: skip
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for ext in ("png", "svg"):
        path = stem.with_suffix(f".{ext}")
        fig.savefig(path, dpi=120)
        written.append(path)
    return written


# ------------------------------------------------------------------ fdo experiment fig10


def figure10(
    agent: Agent,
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
    if not isinstance(agent, Agent):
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
    path.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n")
    return [*written, path]


__all__ = [
    "HeatMaps",
    "cell_states",
    "choose_layout",
    "draw_heatmaps",
    "figure10",
    "option_heatmaps",
    "parse_future",
    "sequence_steps",
    "sequence_through",
    "steps_to",
]
