"""The batched grid-world base class and the `TabularModel` of one env's layout (the `Layout` of
one world instance is `fdo.envs.grid.layout`'s, importable from here too).

A world in ``fdo.envs`` is a deterministic finite MDP once its layout is fixed. The base class
therefore keeps, for a batch of ``B`` envs, one transition table and one label table per env
(stacked along axis 0, states numbered globally as ``b * S + s``), so that ``step`` is two
fancy indexes plus the subclass's observation gather, with no Python loop over envs.

A subclass (see ``letter.py``, ``room.py``) only says how to draw a random layout
(`generate_layout`), how to compile a layout into tables (`compile_layout`) and how to look at
states (`_observe_global`, helped by `_install`, which may precompute per-env observation data).
"""

from __future__ import annotations

import abc
import dataclasses
import functools
import string
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from fdo.envs.batching import checked_actions, fixed_layouts, reset_mask
from fdo.envs.grid import render
from fdo.envs.grid.layout import KEY_COLOURS as KEY_COLOURS  # re-exported
from fdo.envs.grid.layout import Cell, Layout, layout_from_dict
from fdo.envs.labels import check_propositions, masks_of_indices

UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3
ACTION_NAMES = ("up", "right", "down", "left")
#: Row/column displacement of each action, indexed by action.
MOVES = np.array([[-1, 0], [0, 1], [1, 0], [0, -1]], dtype=np.int64)


def view_symmetries() -> tuple[tuple[int, bool, np.ndarray], ...]:
    """The 8 symmetries of a square grid view (the dihedral group), as ``(k, flip, perm)``:
    turn the last two axes by ``k`` quarter turns (``np.rot90(x, k, axes=(-2, -1))``), then
    mirror the columns if ``flip``. Moves are the same in every direction in these worlds and a
    turned layout is as likely as the original, so the optimal value of action ``a`` in a state
    is the value of action ``perm[a]`` in the turned state (test-time averaging in the planner).
    """
    out = []
    for flip in (False, True):
        for k in range(4):
            moved = MOVES.copy()
            for _ in range(k):  # a quarter turn sends (r, c) to (W-1-c, r): (dr, dc) -> (-dc, dr)
                moved = np.stack([-moved[:, 1], moved[:, 0]], axis=1)
            if flip:  # (r, c) -> (r, W-1-c): (dr, dc) -> (dr, -dc)
                moved = moved * np.array([1, -1])
            perm = np.array([int(np.flatnonzero((MOVES == m).all(1))[0]) for m in moved])
            out.append((k, flip, perm))
    return tuple(out)


def letter_names(k: int | None, propositions: Sequence[str] | None) -> tuple[str, ...]:
    """A grid world's letters: ``propositions`` if given (``k``, if also given, must count
    them), else the first ``k`` (default 5) of ``a`` .. ``z``."""
    if propositions is None:
        k = 5 if k is None else k
        if not 1 <= k <= 26:
            raise ValueError(f"k (number of letters) must be in 1..26, got {k}")
        return tuple(string.ascii_lowercase[:k])
    if k is not None and k != len(propositions):
        raise ValueError(f"k={k} but {len(propositions)} propositions were given")
    return tuple(propositions)


def reachable(next_state: np.ndarray, start: int) -> np.ndarray:
    """Boolean mask of the states reachable from ``start`` in a transition table
    ``next_state[s, a]`` (breadth-first, one numpy step per BFS layer)."""
    seen = np.zeros(len(next_state), dtype=bool)
    seen[start] = True
    frontier = np.array([start])
    while frontier.size:
        succ = np.unique(next_state[frontier].reshape(-1))
        frontier = succ[~seen[succ]]
        seen[frontier] = True
    return seen


@dataclass(frozen=True, eq=False)
class TabularModel:
    """The finite MDP of one env's current layout, for the exact oracle and value heat maps.

    States are numbered ``0..S-1``; ``next_state[s, a]`` is the successor of ``s`` under action
    ``a``; ``label[s]`` the index into ``propositions`` of the letter under the agent in ``s``
    (-1 none); ``positions[s]`` the agent's (row, col) in ``s``; ``start`` the env's current
    state. Not every state need be reachable from ``start`` (e.g. the agent inside a wall).
    """

    next_state: np.ndarray
    label: np.ndarray
    start: int
    positions: np.ndarray
    propositions: tuple[str, ...]
    observe_fn: Callable[[np.ndarray], np.ndarray]

    @property
    def num_states(self) -> int:
        return self.next_state.shape[0]

    def observe(self, states: np.ndarray | Sequence[int]) -> np.ndarray:
        """Observations ``(len(states), C, H, W)`` uint8 of this layout in the given states."""
        return self.observe_fn(np.asarray(states, dtype=np.int64).reshape(-1))

    def symbols(self, state: int) -> frozenset[str]:
        """``L(s)``: the set of propositions true in ``state``."""
        lab = int(self.label[state])
        return frozenset() if lab < 0 else frozenset((self.propositions[lab],))


_INT64 = np.dtype(np.int64)


class BatchedGridWorld(abc.ABC):
    """``num_envs`` copies of a grid world stepped at once; state along axis 0.

    Actions are ``0`` up, ``1`` right, ``2`` down, ``3`` left. ``step`` returns observations
    ``(B, C, H, W)`` uint8 and labels ``(B,)`` int64: the mask (`fdo.envs.labels`) of the
    letter under the agent after the move, 0 for none. The batch neither truncates nor auto-resets:
    ``max_episode_steps`` is advice for the task layer and the trainer, which call
    `reset_where` for the envs whose episodes end. All randomness comes from ``self.rng``, a
    ``np.random.Generator`` (re)seeded by ``reset(seed=...)``.
    """

    action_kind = "discrete"  # one of n_actions moves per env (fdo.envs.protocol)

    n_actions: int = 4
    binary_observations: bool = True
    """Observations are 0/1 planes (the ``Box(0, 1)`` of the Gymnasium wrapper), so replay
    buffers store them as bits. A world whose planes hold other values sets this False."""

    def __init__(
        self,
        num_envs: int,
        propositions: Sequence[str],
        height: int,
        width: int,
        num_states: int,
        observation_shape: tuple[int, int, int],
        max_episode_steps: int,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if len(set(propositions)) != len(propositions):
            raise ValueError(f"propositions must be distinct, got {tuple(propositions)}")
        if max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
        self.num_envs = int(num_envs)
        self.propositions: tuple[str, ...] = tuple(propositions)
        check_propositions(self.propositions)
        self.height, self.width = int(height), int(width)
        self.num_states = int(num_states)
        self.observation_shape = tuple(int(x) for x in observation_shape)
        self.max_episode_steps = int(max_episode_steps)
        self.rng = np.random.default_rng()
        B, S = self.num_envs, self.num_states
        self._offset = np.arange(B, dtype=np.int64) * S
        self._next = np.zeros((B * S, self.n_actions), dtype=np.int64)
        self._label = np.full(B * S, -1, dtype=np.int16)  # the letter's index, -1 none
        self._mask = np.zeros(B * S, dtype=np.int64)  # the same as a label mask (fdo.envs.labels)
        self._state = self._offset.copy()
        self._layouts: list[Layout | None] = [None] * B
        self._fixed: list[Layout] | None = None

    @property
    def observation_space(self) -> gym.spaces.Box:
        return gym.spaces.Box(0, 1, self.observation_shape, dtype=np.uint8)

    @property
    def action_space(self) -> gym.spaces.Discrete:
        return gym.spaces.Discrete(self.n_actions)

    @property
    def letter_channels(self) -> tuple[int, ...]:
        """The observation channel that marks each proposition's cells, in proposition order
        (what a goal-plane critic reads; channels 0..k-1 unless a world says otherwise)."""
        return tuple(range(len(self.propositions)))

    # ----- what a subclass writes -----

    @abc.abstractmethod
    def generate_layout(self, rng: np.random.Generator) -> Layout:
        """Draw one random, valid layout from ``rng``."""

    @abc.abstractmethod
    def compile_layout(self, layout: Layout) -> tuple[np.ndarray, np.ndarray, int]:
        """Validate ``layout`` and return ``(next_state (S, A), label (S,), start)`` in local
        state numbers. Raise ValueError for a layout this world cannot hold."""

    @abc.abstractmethod
    def state_positions(self) -> np.ndarray:
        """``(S, 2)`` agent (row, col) of every local state (the same for every layout)."""

    @abc.abstractmethod
    def _observe_global(self, states: np.ndarray) -> np.ndarray:
        """Observations of global states ``b * S + s`` (each in its own env's layout)."""

    def _install(self, b: int, layout: Layout) -> None:  # noqa: B027 (optional hook)
        """Precompute env ``b``'s observation data after its layout changed (default: none)."""

    def _agent_view(self, b: int) -> tuple[Cell, tuple[bool, bool]]:
        """Env ``b``'s agent cell and which keys it holds (for rendering)."""
        s = int(self._state[b] - self._offset[b])
        r, c = self.state_positions()[s]
        return (int(r), int(c)), (False, False)

    # ----- the batched API -----

    def reset(self, seed: int | None = None, layouts: Sequence[Layout] | None = None) -> np.ndarray:
        """Start every env on a new random layout, or on the given fixed ``layouts`` (one per
        env; `reset_where` then re-installs the same ones). Returns the observations."""
        self._fixed = fixed_layouts(self, seed, layouts, self.compile_layout)
        for b in range(self.num_envs):
            self._load(b)
        return self.observe()

    def reset_where(self, mask: np.ndarray) -> np.ndarray:
        """Reset the envs where ``mask`` (B,) is true; returns the observations of all envs."""
        mask = reset_mask(mask, self.num_envs)
        for b in np.flatnonzero(mask):
            self._load(int(b))
        return self.observe()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Move every agent; returns ``(observations (B, C, H, W) uint8, labels (B,) int64)``,
        each label the mask of the letter entered (`fdo.envs.labels`; 0: none)."""
        if self._layouts[0] is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions)
        if a.dtype is not _INT64 or a.shape != self._state.shape:
            a = self._checked_actions(a)
        try:  # bounds-checked, unlike indexing, which would take -1 as the last action
            rows = np.ravel_multi_index((self._state, a), self._next.shape)
        except ValueError:
            self._checked_actions(a)  # names the actions outside 0..n_actions-1
            raise
        self._state = self._next.reshape(-1)[rows]
        return self._observe_global(self._state), self._mask[self._state]

    def _checked_actions(self, a: np.ndarray) -> np.ndarray:
        """``a`` as int64 actions, or ValueError naming the bad ones (`checked_actions`)."""
        return checked_actions(a, self.n_actions, self.num_envs)

    def observe(self) -> np.ndarray:
        """Observations ``(B, C, H, W)`` uint8 of the current states."""
        return self._observe_global(self._state)

    def labels(self) -> np.ndarray:
        """``(B,)`` int64 label masks of the letter under each agent (0: none)."""
        return self._mask[self._state]

    def symbols(self, b: int) -> frozenset[str]:
        """``L(s)`` of env ``b``: the set of proposition names under its agent."""
        lab = int(self._label[self._state[b]])
        return frozenset() if lab < 0 else frozenset((self.propositions[lab],))

    def get_layout(self, b: int) -> Layout:
        layout = self._layouts[b]
        if layout is None:
            raise RuntimeError("call reset() first")
        return layout

    def tabular(self, b: int) -> TabularModel:
        """Env ``b``'s layout as a `TabularModel` (a snapshot; `start` is its current state)."""
        S, off = self.num_states, int(self._offset[b])
        self.get_layout(b)
        return TabularModel(
            next_state=self._next[off : off + S] - off,
            label=self._label[off : off + S].copy(),
            start=int(self._state[b]) - off,
            positions=self.state_positions(),
            propositions=self.propositions,
            observe_fn=functools.partial(self._observe_offset, off),
        )

    def agent_cell(self, b: int = 0) -> Cell:
        """The (row, col) of env ``b``'s agent."""
        return self._agent_view(b)[0]

    def close(self) -> None:  # noqa: B027 (a no-op by design: nothing to release)
        """Nothing to release (NumPy arrays only); the protocol's, for worlds that hold some."""

    def render_ansi(self, b: int = 0) -> str:
        agent, held = self._agent_view(b)
        return render.ansi(self.get_layout(b), agent, held, self.propositions)

    def render_rgb(self, b: int = 0, px: int = 24) -> np.ndarray:
        """``(H * px, W * px, 3)`` uint8 picture of env ``b`` (the full map, not egocentric)."""
        agent, held = self._agent_view(b)
        return render.rgb(self.get_layout(b), agent, held, self.propositions, px)

    # ----- checkpoints -----

    def state_dict(self) -> dict:
        """Everything that fixes the batch's future, as plain data (layouts, each env's state,
        the RNG): what a resumable training checkpoint stores. The observation caches are
        rebuilt from the layouts by `load_state_dict`."""
        if any(layout is None for layout in self._layouts):
            raise RuntimeError("call reset() first")
        return {
            "rng": self.rng.bit_generator.state,
            "layouts": [dataclasses.asdict(layout) for layout in self._layouts],
            "fixed": self._fixed is not None,
            "state": [int(s) for s in self._state - self._offset],
        }

    def load_state_dict(self, state: dict) -> None:
        layouts = [layout_from_dict(d) for d in state["layouts"]]
        if len(layouts) != self.num_envs or len(state["state"]) != self.num_envs:
            raise ValueError(f"world state of {len(layouts)} envs for a batch of {self.num_envs}")
        for layout in layouts:
            self.compile_layout(layout)  # validate all before changing any env
        self._fixed = list(layouts) if state["fixed"] else None
        for b, layout in enumerate(layouts):
            self._load(b, layout)
        local = np.asarray(state["state"], dtype=np.int64)
        if (local < 0).any() or (local >= self.num_states).any():
            raise ValueError("world state holds a state number outside the world")
        self._state = self._offset + local
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = state["rng"]

    # ----- internals -----

    def _observe_offset(self, off: int, states: np.ndarray) -> np.ndarray:
        return self._observe_global(np.asarray(states, dtype=np.int64) + off)

    def _load(self, b: int, layout: Layout | None = None) -> None:
        if layout is None:
            layout = self._fixed[b] if self._fixed is not None else self.generate_layout(self.rng)
        nxt, lab, start = self.compile_layout(layout)
        S, off = self.num_states, int(self._offset[b])
        self._next[off : off + S] = nxt + off
        self._label[off : off + S] = lab
        self._mask[off : off + S] = masks_of_indices(lab)
        self._state[b] = off + start
        self._layouts[b] = layout
        self._install(b, layout)
