"""Heat maps of one option's value over the grid under different futures (paper Figure 10):
the data and its picture.

`HeatMaps` holds, for one layout, one subgoal ``g`` and futures ``xi``, the agent's
``max_a Q_g(s, a; xi)`` (and ``V(s; g xi)``) on every cell the agent could stand on, beside the
exact optimum of the same quantity: the discounted return of completing ``g, xi[0], xi[1], ...``
in order by the fewest steps (reward ``-c`` per step and ``R_F`` on the last subgoal, as the
critic is trained), so that a picture can be read against what it should look like. Walls, and
cells the agent cannot be in with the chosen inventory, are NaN. `draw_heatmaps` draws it.

`fdo.evaluate.fig10` computes the maps (`option_heatmaps`) and runs ``fdo experiment fig10``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fdo.envs.grid.core import KEY_COLOURS, Layout
from fdo.envs.grid.render import text_rows
from fdo.logic import Literal

Future = tuple[Literal, ...]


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
    """``(H, W)`` state of each cell (-1: none), see `fdo.evaluate.fig10.cell_states`."""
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
            "layout": text_rows(self.layout, self.propositions),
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


__all__ = ["Future", "HeatMaps", "draw_heatmaps", "future_name", "parse_future"]
