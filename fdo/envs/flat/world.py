"""The batched FlatWorld: DeepLTL's third world (after Voloshin et al. 2023), ``B`` copies at once.

A point agent moves in the square ``[-2, 2]²`` among nine coloured circles (seven colours; two
are red and two green). The state and the observation are the agent's position ``(x, y)``;
there is no velocity, no wall and no layout beyond the start. An action is one of eight compass
directions (diagonals of unit length) or stay, and a step moves ``0.08`` along it. A colour
holds while the agent is *strictly* inside one of its circles (distance to the centre below the
radius). Circles overlap, so a label may hold several colours: exactly the 13 assignments of
`ASSIGNMENTS` occur. Leaving the square is a failure (`failed`); DeepLTL's env ends the episode
there with reward -1, this batch leaves the ending to the task layer, as every batch does.

Positions are kept in float64 and moved exactly as DeepLTL moves them (``pos + direction *
0.08``), so labels and failures match its env step for step; observations are their float32
copies. Everything in `BatchedFlatWorld.step` is vectorised over the batch.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from fdo.envs.batching import checked_actions, fixed_layouts, reset_mask
from fdo.envs.labels import check_propositions, symbols_of

BOUND = 2.0
"""The square is ``[-BOUND, BOUND]²``; a position beyond it on either axis has failed."""
STEP = 0.08
"""How far one step moves (DeepLTL's ``delta_t`` times a unit direction)."""

CIRCLES: tuple[tuple[str, float, float, float], ...] = (
    ("red", -1.4, 0.55, 0.4),
    ("magenta", -1.1, 1.1, 0.5),
    ("yellow", -1.0, -1.2, 0.3),
    ("orange", -1.53, -0.5, 0.32),
    ("blue", 0.1, 0.0, 0.8),
    ("red", 0.5, -1.3, 0.35),
    ("green", 0.7, 0.7, 0.5),
    ("green", 1.5, -0.75, 0.4),
    ("aqua", 0.8, 0.2, 0.3),
)
"""``(colour, x, y, radius)`` of the nine circles, in DeepLTL's order."""

PROPOSITIONS: tuple[str, ...] = tuple(sorted({c[0] for c in CIRCLES}))
"""The colours, sorted (as DeepLTL's ``get_propositions``): aqua, blue, green, magenta,
orange, red, yellow. Bit ``i`` of a label is ``PROPOSITIONS[i]``."""

ASSIGNMENTS: frozenset[frozenset[str]] = frozenset(
    frozenset(a)
    for a in (
        (),
        ("red",),
        ("magenta",),
        ("red", "magenta"),
        ("blue",),
        ("green",),
        ("aqua",),
        ("blue", "green"),
        ("green", "aqua"),
        ("blue", "aqua"),
        ("blue", "green", "aqua"),
        ("yellow",),
        ("orange",),
    )
)
"""The 13 sets of colours that hold somewhere in the square (DeepLTL's
``get_possible_assignments``)."""

_D = 1 / np.sqrt(2)
DIRECTIONS = np.array(
    [[0, 1], [1, 0], [0, -1], [-1, 0], [_D, _D], [_D, -_D], [-_D, _D], [-_D, -_D], [0, 0]],
    dtype=np.float64,
)
"""The unit direction of each action, in DeepLTL's numbering (+y is up)."""
ACTION_NAMES = (
    "up",
    "right",
    "down",
    "left",
    "up-right",
    "down-right",
    "up-left",
    "down-left",
    "stay",
)

_MOVES = DIRECTIONS * STEP  # what DeepLTL adds to the position: direction * delta_t
_MOVES.setflags(write=False)
_CX = np.array([c[1] for c in CIRCLES])
_CY = np.array([c[2] for c in CIRCLES])
_R = np.array([c[3] for c in CIRCLES])
_BITS = np.array([1 << PROPOSITIONS.index(c[0]) for c in CIRCLES], dtype=np.int64)
_INT64 = np.dtype(np.int64)
_HIGH = np.float32(BOUND + STEP)  # the farthest an observation gets on the step that fails
_TRAIL = 1001  # the most positions a picture's trail keeps (the start and 1,000 steps)


def colour_rgb(name: str) -> np.ndarray:
    """RGB (0-255) of a circle's colour: matplotlib's colour of that name, as DeepLTL draws
    them (``green`` is matplotlib's dark green, 0 128 0)."""
    from matplotlib.colors import to_rgb

    return np.round(255 * np.array(to_rgb(name), dtype=np.float64))


@dataclass(frozen=True)
class FlatLayout:
    """What fixes a FlatWorld episode: the agent's start (the circles never change)."""

    x: float
    y: float

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> FlatLayout:
        return cls(float(d["x"]), float(d["y"]))


def label_masks(xy: np.ndarray) -> np.ndarray:
    """``(N,)`` int64 label masks of the positions ``xy (N, 2)``: the bits of every colour one of
    whose circles holds the point strictly inside."""
    xy = np.asarray(xy, dtype=np.float64)
    dx = xy[:, 0:1] - _CX
    dx *= dx
    dy = xy[:, 1:2] - _CY
    dy *= dy
    dx += dy
    np.sqrt(dx, out=dx)
    return (dx < _R) @ _BITS


class BatchedFlatWorld:
    """``num_envs`` FlatWorlds (module docstring): a ``ReplayableWorld`` of ``Discrete(9)``
    actions whose layout is the start position (`FlatLayout`).

    Args:
        num_envs: batch size ``B``.
        max_episode_steps: the episode limit advised to the task layer (DeepLTL's 500).
    """

    action_kind = "discrete"  # fdo.envs.protocol
    single_label = False  # overlapping circles: a step may hold several colours
    label_sets = ASSIGNMENTS  # the 13 sets of colours that can hold together
    shield_recall = (
        0.8  # the mask's kappa catches 80% of entering moves (docs/envs.md, "FlatWorld")
    )
    n_actions = 9
    binary_observations = False
    observation_shape = (2,)

    def __init__(self, num_envs: int = 1, max_episode_steps: int = 500) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
        check_propositions(PROPOSITIONS)
        self.num_envs = int(num_envs)
        self.max_episode_steps = int(max_episode_steps)
        self.propositions: tuple[str, ...] = PROPOSITIONS
        self.rng = np.random.default_rng()
        B = self.num_envs
        self._pos = np.zeros((B, 2), dtype=np.float64)
        self._labels = np.zeros(B, dtype=np.int64)
        self._start = np.zeros((B, 2), dtype=np.float64)  # the layouts, as an array
        self._ready = False  # reset() has been called
        self._fixed: list[FlatLayout] | None = None
        self._fixed_xy: np.ndarray | None = None
        # Pictures: a ring of the last positions of all envs, written by one slice a step;
        # env b's trail runs from step _since[b] (its reset) to the current step _t.
        T = min(self.max_episode_steps + 1, _TRAIL)
        self._trail = np.zeros((T, B, 2), dtype=np.float32)
        self._t = 0
        self._since = np.zeros(B, dtype=np.int64)

    # ----- spaces -----

    @property
    def observation_space(self) -> gym.spaces.Box:
        """``Box(-2.08, 2.08, (2,), float32)``: the square and the one step beyond it that ends
        an episode by failure."""
        return gym.spaces.Box(-_HIGH, _HIGH, self.observation_shape, dtype=np.float32)

    @property
    def action_space(self) -> gym.spaces.Discrete:
        return gym.spaces.Discrete(self.n_actions)

    # ----- layouts -----

    def generate_layout(self, rng: np.random.Generator) -> FlatLayout:
        """A uniform start in the square where no colour holds (redrawn until none does)."""
        return _layout(self._draw(rng, 1)[0])

    def check_layout(self, layout: FlatLayout) -> None:
        """Raise ValueError for a start this world cannot hold (not finite, off the square)."""
        if not isinstance(layout, FlatLayout):
            raise ValueError(f"a FlatWorld layout is a FlatLayout, got {type(layout).__name__}")
        x, y = layout.x, layout.y
        if not (math.isfinite(x) and math.isfinite(y)) or max(abs(x), abs(y)) > BOUND:
            raise ValueError(f"start ({x}, {y}) is not in the square [-{BOUND}, {BOUND}]²")

    def get_layout(self, b: int) -> FlatLayout:
        if not self._ready:
            raise RuntimeError("call reset() first")
        if self._fixed is not None:
            return self._fixed[b]
        return _layout(self._start[b])

    # ----- the batched API -----

    def reset(
        self, seed: int | None = None, layouts: Sequence[FlatLayout] | None = None
    ) -> np.ndarray:
        """New random starts in every env (from ``self.rng``, reseeded by ``seed``), or the given
        fixed ``layouts`` (one per env; `reset_where` then re-installs them). The observations."""
        self._fixed = fixed_layouts(self, seed, layouts, self.check_layout)
        self._fixed_xy = None if self._fixed is None else _xy(self._fixed)
        self._ready = True
        return self.reset_where(np.ones(self.num_envs, dtype=bool))

    def reset_where(self, mask: np.ndarray) -> np.ndarray:
        """Reset the envs where ``mask`` (B,) is true; returns the observations of all envs."""
        if not self._ready:
            raise RuntimeError("call reset() before reset_where()")
        idx = np.flatnonzero(reset_mask(mask, self.num_envs))
        if not len(idx):
            return self.observe()
        if self._fixed_xy is None:
            start = self._draw(self.rng, len(idx))
            self._labels[idx] = 0  # drawn where none holds
        else:
            start = self._fixed_xy[idx]
            self._labels[idx] = label_masks(start)
        self._start[idx] = start
        self._pos[idx] = start
        self._since[idx] = self._t
        self._trail[self._t % len(self._trail), idx] = start
        return self.observe()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Move every agent: ``actions (B,)`` integers in 0..8 (`ACTION_NAMES`). Returns
        ``(observations (B, 2) float32, labels (B,) int64)``, each label the mask of every
        colour that holds after the step (`fdo.envs.labels`; 0: none)."""
        if not self._ready:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions)
        if a.dtype is not _INT64 or a.shape != (self.num_envs,):
            a = self._checked_actions(a)
        if a.view(np.uint64).max() >= self.n_actions:  # as unsigned, a negative one is too big
            self._checked_actions(a)  # names the actions outside 0..8
        pos = self._pos
        pos += _MOVES[a]
        self._labels = label_masks(pos)
        self._t += 1
        self._trail[self._t % len(self._trail)] = pos
        return pos.astype(np.float32), self._labels.copy()

    def _checked_actions(self, a: np.ndarray) -> np.ndarray:
        """``a`` as int64 actions, or ValueError naming the bad ones (`checked_actions`)."""
        return checked_actions(a, self.n_actions, self.num_envs)

    def observe(self) -> np.ndarray:
        """Observations ``(B, 2)`` float32: every agent's position."""
        return self._pos.astype(np.float32)

    def labels(self) -> np.ndarray:
        """``(B,)`` int64 label masks: every colour whose circle holds each agent (0: none)."""
        return self._labels.copy()

    def symbols(self, b: int) -> frozenset[str]:
        """The colours that hold in env ``b``."""
        return symbols_of(self._labels[b], self.propositions)

    def failed(self) -> np.ndarray:
        """``(B,)`` bool: the agent is beyond the square (``|x| > 2`` or ``|y| > 2``; on its
        edge is still inside). The batch does not end the episode; the task layer treats it as
        a failure (DeepLTL's env terminates there with reward -1)."""
        return (np.abs(self._pos) > BOUND).any(axis=1)

    def step_lower_bound(self, sequences, b: int = 0) -> int | None:
        """A lower bound on the steps env ``b`` needs from its start to meet one of
        ``sequences`` (each a list of subgoals, a subgoal a tuple of options: a colour, or a
        set of colours that all hold): `fdo.envs.flat.bound.step_lower_bound`."""
        from fdo.envs.flat.bound import step_lower_bound

        return step_lower_bound(self._start[b], sequences)

    def one_step(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``n`` positions where no colour holds, half of them within two steps of a circle's
        edge, as observations ``(n, 2)`` float32, and the label mask after each action from each
        ``(n, 9)`` int64: what an unsafe-action threshold is fitted on
        (`fdo.planner.safety.calibrate_kappa`). The batch's own state is untouched."""
        far = self._draw(rng, n - n // 2)
        near = np.zeros((0, 2))
        while len(near) < n // 2:
            c = rng.integers(len(CIRCLES), size=n)
            angle = rng.uniform(0, 2 * np.pi, size=n)
            radius = _R[c] + rng.uniform(0, 2 * STEP, size=n)
            pts = np.stack([_CX[c] + radius * np.cos(angle), _CY[c] + radius * np.sin(angle)], 1)
            ok = (label_masks(pts) == 0) & (np.abs(pts) <= BOUND).all(1)
            near = np.concatenate([near, pts[ok]])[: n // 2]
        pos = np.concatenate([far, near])
        after = label_masks((pos[:, None, :] + _MOVES[None]).reshape(-1, 2))
        return pos.astype(np.float32), after.reshape(len(pos), self.n_actions)

    def robot_xy(self) -> np.ndarray:
        """``(B, 2)`` float64: every agent's position (the name the evaluation reads)."""
        return self._pos.copy()

    def close(self) -> None:
        """Nothing to release."""

    # ----- rendering -----

    def trail(self, b: int = 0) -> np.ndarray:
        """``(n, 2)`` float32: env ``b``'s positions since its reset, the start first (at most
        the last ``max_episode_steps + 1``, and 1,001)."""
        T = len(self._trail)
        n = min(self._t - int(self._since[b]), T - 1) + 1
        steps = np.arange(self._t - n + 1, self._t + 1) % T
        return self._trail[steps, b].copy()

    def render_rgb(self, b: int = 0, size: int = 256) -> np.ndarray:
        """``(size, size, 3)`` uint8 picture of env ``b`` (NumPy only): the square ``±2.1`` seen
        from above (+y up), the circles alpha-blended in their colours (overlaps mix), the
        square's edge, the agent's trail since its reset, its start (grey) and the agent
        (black)."""
        self.get_layout(b)
        half = BOUND + 0.1
        px = size / (2 * half)
        centres = (np.arange(size) + 0.5) / px - half
        X, Y = np.meshgrid(centres, -centres)  # row 0 is the top (+y)
        img = np.full((size, size, 3), 255.0)
        ring = 1.0 / px
        for colour, cx, cy, r in CIRCLES:
            d = np.hypot(X - cx, Y - cy)
            fill = colour_rgb(colour)
            inside = d < r
            img[inside] = 0.6 * img[inside] + 0.4 * fill
            img[np.abs(d - r) <= 0.6 * ring] = 0.5 * fill
        edge = (np.abs(np.abs(X) - BOUND) <= ring) & (np.abs(Y) <= BOUND + ring)
        edge |= (np.abs(np.abs(Y) - BOUND) <= ring) & (np.abs(X) <= BOUND + ring)
        img[edge] = (90, 90, 90)
        trail = self.trail(b).astype(np.float64)
        if len(trail) > 1:  # each segment sampled densely enough to leave no gap
            seg = np.diff(trail, axis=0)
            k = np.maximum(1, np.ceil(np.hypot(*seg.T) * px * 2).astype(int))
            t = np.concatenate([np.arange(m) / m for m in k])
            pts = np.repeat(trail[:-1], k, axis=0) + np.repeat(seg, k, axis=0) * t[:, None]
            _dots(img, pts, px, half, (60, 60, 60))
        sx, sy = trail[0]
        img[np.hypot(X - sx, Y - sy) <= 0.05] = (150, 150, 150)
        x, y = self._pos[b]
        img[np.hypot(X - x, Y - y) <= 0.07] = (0, 0, 0)
        return img.clip(0, 255).astype(np.uint8)

    def render_ansi(self, b: int = 0, cells: int = 29) -> str:
        """A ``cells x cells`` character map of the square: a colour's first letter where it
        alone holds, ``*`` where several do, ``.`` where none, ``@`` the agent (on the edge
        when it has left), then a line with its position and the colours that hold."""
        self.get_layout(b)
        cell = 2 * BOUND / cells
        centres = (np.arange(cells) + 0.5) * cell - BOUND
        X, Y = np.meshgrid(centres, -centres)
        masks = label_masks(np.stack([X.ravel(), Y.ravel()], axis=1)).reshape(cells, cells)
        chars = np.full((cells, cells), ".", dtype="<U1")
        for i, p in enumerate(self.propositions):
            chars[masks == 1 << i] = p[0]
        chars[(masks & (masks - 1)) != 0] = "*"
        x, y = self._pos[b]
        r = int(np.clip((BOUND - y) // cell, 0, cells - 1))
        c = int(np.clip((x + BOUND) // cell, 0, cells - 1))
        chars[r, c] = "@"
        held = ", ".join(sorted(self.symbols(b))) or "none"
        where = f"@ ({x:.2f}, {y:.2f}); holds: {held}" + (
            "; left the square" if self.failed()[b] else ""
        )
        return "".join("".join(row) + "\n" for row in chars) + where + "\n"

    # ----- checkpoints -----

    def state_dict(self) -> dict:
        """The batch's whole future as plain data: starts, positions and the generator (the
        trails for pictures are not kept)."""
        if not self._ready:
            raise RuntimeError("call reset() first")
        return {
            "rng": self.rng.bit_generator.state,
            "layouts": [self.get_layout(b).to_dict() for b in range(self.num_envs)],
            "fixed": self._fixed is not None,
            "positions": self._pos.tolist(),
        }

    def load_state_dict(self, state: dict) -> None:
        layouts = [FlatLayout.from_dict(d) for d in state["layouts"]]
        pos = np.asarray(state["positions"], dtype=np.float64)
        if len(layouts) != self.num_envs or pos.shape != self._pos.shape:
            raise ValueError(f"world state of {len(layouts)} envs for a batch of {self.num_envs}")
        if not np.isfinite(pos).all():
            raise ValueError("world state holds a position that is not finite")
        for layout in layouts:
            self.check_layout(layout)
        self._fixed = list(layouts) if state["fixed"] else None
        self._fixed_xy = None if self._fixed is None else _xy(self._fixed)
        self._start[:] = _xy(layouts)
        self._ready = True
        self._pos[:] = pos
        self._labels = label_masks(self._pos)
        self._t = 0
        self._since[:] = 0
        self._trail[0] = self._pos
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = state["rng"]

    # ----- internals -----

    @staticmethod
    def _draw(rng: np.random.Generator, n: int) -> np.ndarray:
        """``(n, 2)`` uniform positions in the square, each redrawn (all rejected rows of a
        round at once) until no colour holds there."""
        pos = rng.uniform(-BOUND, BOUND, size=(n, 2))
        bad = np.flatnonzero(label_masks(pos))
        while len(bad):
            pos[bad] = rng.uniform(-BOUND, BOUND, size=(len(bad), 2))
            bad = bad[label_masks(pos[bad]) != 0]
        return pos


def _layout(xy: np.ndarray) -> FlatLayout:
    return FlatLayout(float(xy[0]), float(xy[1]))


def _xy(layouts: Sequence[FlatLayout]) -> np.ndarray:
    return np.array([(layout.x, layout.y) for layout in layouts], dtype=np.float64)


def _dots(img: np.ndarray, pts: np.ndarray, px: float, half: float, colour) -> None:
    size = img.shape[0]
    cols = np.floor((pts[:, 0] + half) * px).astype(int)
    rows = np.floor((half - pts[:, 1]) * px).astype(int)
    ok = (rows >= 0) & (rows < size) & (cols >= 0) & (cols < size)
    img[rows[ok], cols[ok]] = colour
