"""The Letter world (paper Section 4.1, Figure 4(a); LTL2Action's letter world)."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from fdo.envs.grid.core import MOVES, BatchedGridWorld, Layout, letter_names
from fdo.envs.single import GridWorldEnv

# Above this many bytes per env, observations are gathered from a tiled map at each step
# instead of being read from a table of all egocentric views.
_TABLE_BYTES_PER_ENV = 128 * 1024
_MAX_TRIES = 1000


def letter_layout(
    rng: np.random.Generator, n: int, m: int, k: int, balanced: bool = False
) -> Layout:
    """A random Letter layout: ``m`` of the ``n * n`` cells hold one of ``k`` letters, every
    letter at least once (``balanced``: each ``m // k`` or ``m // k + 1`` times, else the
    ``m - k`` extra cells draw their letter uniformly); the agent starts on an empty cell from
    which every letter cell is reachable without stepping on another letter."""
    for _ in range(_MAX_TRIES):
        cells = rng.choice(n * n, size=m + 1, replace=False)
        if balanced:
            extra = rng.choice(k, size=m % k, replace=False)
            ids = np.concatenate([np.repeat(np.arange(k), m // k), extra])
        else:
            ids = np.concatenate([np.arange(k), rng.integers(0, k, size=m - k)])
        grid = np.full(n * n, -1, dtype=np.int16)
        grid[cells[1:]] = rng.permutation(ids)
        agent = int(cells[0])
        if _all_letters_reachable(grid, agent, n):
            return Layout.from_arrays(grid.reshape(n, n), divmod(agent, n))
    raise ValueError(f"could not lay out m={m} letter cells on a {n}x{n} grid: m is too dense")


def _all_letters_reachable(grid: np.ndarray, agent: int, n: int) -> bool:
    """BFS on the torus from ``agent`` through empty cells; letter cells end a path."""
    seen = np.zeros(n * n, dtype=bool)
    seen[agent] = True
    queue = deque([agent])
    while queue:
        r, c = divmod(queue.popleft(), n)
        for dr, dc in MOVES:
            nb = ((r + dr) % n) * n + (c + dc) % n
            if not seen[nb]:
                seen[nb] = True
                if grid[nb] < 0:
                    queue.append(nb)
    return bool(seen[grid >= 0].all())


class BatchedLetterWorld(BatchedGridWorld):
    """``num_envs`` Letter worlds (see `LetterEnv` for the description); the hot path.

    Args:
        num_envs: batch size ``B``.
        n: the grid is ``n x n`` and wraps around (a torus).
        m: number of cells holding a letter (``k <= m < n * n``).
        k: number of distinct letters (``propositions`` ``a``, ``b``, ...).
        propositions: custom letter names instead of ``a``.. (then ``k = len(propositions)``).
        balanced: every letter appears ``m // k`` or ``m // k + 1`` times (else: once each,
            plus ``m - k`` letters drawn at random).
        max_episode_steps: the episode limit advised to the task layer and trainer.
    """

    def __init__(
        self,
        num_envs: int = 1,
        n: int = 7,
        m: int = 10,
        k: int | None = None,
        propositions: Sequence[str] | None = None,
        balanced: bool = False,
        max_episode_steps: int = 75,
    ) -> None:
        propositions = letter_names(k, propositions)
        k = len(propositions)
        if n < 2:
            raise ValueError(f"n (grid size) must be >= 2, got {n}")
        if not k <= m < n * n:
            raise ValueError(
                f"m (letter cells) must satisfy k <= m < n*n (k={k}, n*n={n * n}), got m={m}"
            )
        self.n, self.m, self.k, self.balanced = n, m, k, balanced
        super().__init__(num_envs, propositions, n, n, n * n, (k, n, n), max_episode_steps)
        cells = np.arange(n * n)
        rows, cols = cells // n, cells % n
        self._positions = np.stack([rows, cols], axis=1)
        self._shared_next = np.stack(
            [((rows + dr) % n) * n + (cols + dc) % n for dr, dc in MOVES], axis=1
        )
        # The egocentric view of state p is the n x n window of the map tiled 2 x 2 whose
        # top-left corner is (row - n//2, col - n//2) mod n: the agent sits at (n//2, n//2).
        h = n // 2
        self._win_r, self._win_c = (rows - h) % n, (cols - h) % n
        self._use_table = n * n * k * n * n <= _TABLE_BYTES_PER_ENV
        B = self.num_envs
        if self._use_table:
            self._table = np.zeros((B * n * n, k, n, n), dtype=np.uint8)
            ar = np.arange(n)
            self._view_r = (self._win_r[:, None] + ar) % n  # (S, n) map rows of each view
            self._view_c = (self._win_c[:, None] + ar) % n
        else:
            self._tiled = np.zeros((B, k, 2 * n - 1, 2 * n - 1), dtype=np.uint8)
            self._windows = sliding_window_view(self._tiled, (n, n), axis=(2, 3))

    # ``_windows`` is a view of ``_tiled``: pickled, it would become a copy frozen at the save,
    # and every layout installed after a resume would be drawn into ``_tiled`` but never seen
    # (a resumed run would train on observations of layouts that are not there).
    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("_windows", None)
        return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        state.pop("_windows", None)  # checkpoints written before this fix hold a stale copy
        self.__dict__.update(state)
        if not self._use_table:
            self._windows = sliding_window_view(self._tiled, (self.n, self.n), axis=(2, 3))

    def generate_layout(self, rng: np.random.Generator) -> Layout:
        return letter_layout(rng, self.n, self.m, self.k, self.balanced)

    def compile_layout(self, layout: Layout) -> tuple[np.ndarray, np.ndarray, int]:
        n = self.n
        if layout.shape != (n, n):
            raise ValueError(f"layout is {layout.shape}, this world is {n}x{n}")
        if layout.walls is not None or any(layout.keys) or any(layout.locks):
            raise ValueError("the Letter world has no walls, keys or locks")
        grid = layout.letter_array()
        if grid.min() < -1 or grid.max() >= self.k:
            raise ValueError(f"letter indices must be in -1..{self.k - 1}")
        r, c = layout.agent
        if not (0 <= r < n and 0 <= c < n) or grid[r, c] >= 0:
            raise ValueError(f"the agent must start on an empty cell, got {layout.agent}")
        return self._shared_next, grid.reshape(-1), r * n + c

    def state_positions(self) -> np.ndarray:
        return self._positions

    def _install(self, b: int, layout: Layout) -> None:
        n, k = self.n, self.k
        grid = layout.letter_array()
        onehot = (grid[None] == np.arange(k, dtype=np.int16)[:, None, None]).astype(np.uint8)
        if self._use_table:
            views = onehot[:, self._view_r[:, :, None], self._view_c[:, None, :]]  # (k, S, n, n)
            self._table[b * n * n : (b + 1) * n * n] = views.transpose(1, 0, 2, 3)
        else:
            self._tiled[b] = np.tile(onehot, (1, 2, 2))[:, : 2 * n - 1, : 2 * n - 1]

    def _observe_global(self, states: np.ndarray) -> np.ndarray:
        if self._use_table:
            return self._table[states]
        b, s = np.divmod(states, self.num_states)
        return self._windows[b, :, self._win_r[s], self._win_c[s]]


class LetterEnv(GridWorldEnv):
    """## Description

    The Letter world of the paper (Section 4.1, Figure 4(a)), a variant of LTL2Action's letter
    world: an ``n x n`` grid that wraps around (a torus), ``m`` of whose cells hold one of ``k``
    letters (some letters repeat, so a letter can be reached in several ways). A task (see
    `fdo.envs.task.TaskEnv`) asks to visit letters in a temporal-logic pattern.

    ## Action Space

    ``Discrete(4)``: 0 up, 1 right, 2 down, 3 left. Moving off an edge enters the opposite edge.

    ## Observation Space

    ``Box(0, 1, (k, n, n), uint8)``, egocentric: the map rolled so that the agent sits in cell
    ``(n // 2, n // 2)``; channel ``i`` is 1 where letter ``propositions[i]`` is.

    ## Rewards

    None (0.0): rewards belong to the task. ``info["propositions"]`` is the frozenset of letters
    under the agent (at most one).

    ## Starting State

    A new random map on every reset: the agent on an empty cell, every letter cell reachable
    from it without stepping on another letter.

    ## Episode End

    Never terminates; truncated at the registered ``max_episode_steps``.

    ## Arguments

    ``n`` (7), ``m`` (10), ``k`` (5), ``propositions`` (custom names), ``balanced`` (False),
    ``max_episode_steps`` (75), ``render_mode`` (``"rgb_array"`` or ``"ansi"``). Registered as
    ``fdo/Letter-v0``, ``fdo/LetterWorld-v0``, ``fdo/Letter10-v0``, ``fdo/Letter15-v0``,
    ``fdo/Letter20-v0`` (see ``fdo/envs/registry.py``).
    """

    world_cls = BatchedLetterWorld
