"""The Room world (paper Section 4.1, Figure 4(b)): four rooms, two locked corridors, keys."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fdo.envs.grid.core import MOVES, BatchedGridWorld, Cell, Layout, letter_names, reachable
from fdo.envs.single import GridWorldEnv

_MAX_TRIES = 1000
GREEN, YELLOW = 0, 1


def room_cells(size: int) -> list[np.ndarray]:
    """The interior cells ``(N, 2)`` of the four rooms of a ``size x size`` map, in the order
    top-left, top-right, bottom-right, bottom-left."""
    h = size // 2
    lo, hi = np.arange(1, h), np.arange(h + 1, size - 1)
    spans = [(lo, lo), (lo, hi), (hi, hi), (hi, lo)]
    return [np.stack(np.meshgrid(rs, cs, indexing="ij"), -1).reshape(-1, 2) for rs, cs in spans]


def room_layout(rng: np.random.Generator, size: int, m: int, k: int) -> Layout:
    """A random Room layout, resampled until every lock can be opened and every letter reached.

    The map is walled around and split by a wall row and a wall column through the middle into
    four rooms; each of the four dividing wall segments has one doorway (a one-cell corridor) at
    a random place. Two random corridors get the green and the yellow lock. The agent, the
    ``m`` letter cells (each of the ``k`` letters at least once) and the two keys occupy distinct
    random room cells; the agent starts in a random room.
    """
    h = size // 2
    base = np.zeros((size, size), dtype=bool)
    base[[0, -1, h], :] = True
    base[:, [0, -1, h]] = True
    rooms = room_cells(size)
    lo, hi = np.arange(1, h), np.arange(h + 1, size - 1)
    for _ in range(_MAX_TRIES):
        doors = [
            (int(rng.choice(lo)), h),  # top-left | top-right
            (h, int(rng.choice(hi))),  # top-right | bottom-right
            (int(rng.choice(hi)), h),  # bottom-right | bottom-left
            (h, int(rng.choice(lo))),  # bottom-left | top-left
        ]
        walls = base.copy()
        for d in doors:
            walls[d] = False
        locked = rng.choice(4, size=2, replace=False)
        locks = (doors[locked[0]], doors[locked[1]])
        start_room = rooms[int(rng.integers(4))]
        agent = start_room[int(rng.integers(len(start_room)))]
        free = np.concatenate(rooms)
        free = free[(free != agent).any(axis=1)]
        picked = free[rng.choice(len(free), size=m + 2, replace=False)]
        ids = rng.permutation(np.concatenate([np.arange(k), rng.integers(0, k, size=m - k)]))
        letters = np.full((size, size), -1, dtype=np.int16)
        letters[picked[:m, 0], picked[:m, 1]] = ids
        keys = (tuple(picked[m]), tuple(picked[m + 1]))
        layout = Layout.from_arrays(letters, tuple(agent), walls, keys, locks)
        if _solvable(layout):
            return layout
    raise ValueError(f"could not lay out a Room of size={size} with m={m} letter cells")


def _solvable(layout: Layout) -> bool:
    """Every lock can be opened and every letter cell reached from the start (BFS)."""
    nxt, _, start = _compile(layout)
    seen = reachable(nxt, start)
    W = layout.shape[1]
    visited_cells = set((np.flatnonzero(seen) // 4).tolist())
    targets = [r * W + c for r, c in zip(*np.nonzero(layout.letter_array() >= 0), strict=True)]
    targets += [lk[0] * W + lk[1] for lk in layout.locks if lk is not None]
    return all(t in visited_cells for t in targets)


def _compile(layout: Layout) -> tuple[np.ndarray, np.ndarray, int]:
    """Tables over states ``cell * 4 + held`` (bit 0: holding the green key, bit 1: yellow)."""
    H, W = layout.shape
    walls = layout.wall_array().reshape(-1)
    letters = layout.letter_array().reshape(-1)
    S = H * W * 4
    s = np.arange(S)
    cell, held = s // 4, s % 4
    r, c = cell // W, cell % W
    lock_of = np.full(H * W, -1)
    key_of = np.zeros(H * W, dtype=np.int64)
    for i in (GREEN, YELLOW):
        if layout.locks[i] is not None:
            lock_of[layout.locks[i][0] * W + layout.locks[i][1]] = i
        if layout.keys[i] is not None:
            key_of[layout.keys[i][0] * W + layout.keys[i][1]] |= 1 << i
    nxt = np.empty((S, 4), dtype=np.int64)
    for a, (dr, dc) in enumerate(MOVES):
        t = np.clip(r + dr, 0, H - 1) * W + np.clip(c + dc, 0, W - 1)
        lock = lock_of[t]
        locked = (lock >= 0) & ((held >> np.maximum(lock, 0)) & 1 == 0)
        new_cell = np.where(walls[t] | locked, cell, t)
        nxt[:, a] = new_cell * 4 + (held | key_of[new_cell])
    ar, ac = layout.agent
    return nxt, letters[cell], (ar * W + ac) * 4


class BatchedRoomWorld(BatchedGridWorld):
    """``num_envs`` Room worlds (see `RoomEnv` for the description).

    Args:
        num_envs: batch size ``B``.
        size: the map is ``size x size`` including the outer walls (odd, >= 7); each room has a
            ``(size - 3) / 2`` square interior (9: 3x3 rooms, 11: 4x4 rooms).
        m: number of cells holding a letter; ``k``, ``propositions``, ``max_episode_steps`` as
            for `fdo.envs.grid.letter.BatchedLetterWorld`.
    """

    def __init__(
        self,
        num_envs: int = 1,
        size: int = 9,
        m: int = 8,
        k: int | None = None,
        propositions: Sequence[str] | None = None,
        max_episode_steps: int = 100,
        egocentric: bool = False,
    ) -> None:
        propositions = letter_names(k, propositions)
        k = len(propositions)
        if size < 7 or size % 2 == 0:
            raise ValueError(f"size (map side incl. walls) must be odd and >= 7, got {size}")
        room_area = 4 * ((size - 3) // 2) ** 2
        if not k <= m <= room_area - 3:
            raise ValueError(
                f"m (letter cells) must satisfy k <= m <= {room_area - 3} (room cells minus "
                f"agent and two keys) for size={size}, k={k}; got m={m}"
            )
        self.size, self.m, self.k = size, m, k
        self.egocentric = egocentric
        side = 2 * size - 1 if egocentric else size
        super().__init__(
            num_envs, propositions, size, size, size * size * 4, (k + 8, side, side),
            max_episode_steps,
        )  # fmt: skip
        cells = np.arange(self.num_states) // 4
        self._positions = np.stack([cells // size, cells % size], axis=1)
        # per env and held-keys combination: everything but the agent
        self._static = np.zeros((self.num_envs * 4, k + 8, size, size), dtype=np.uint8)

    # channel layout
    @property
    def channels(self) -> tuple[str, ...]:
        """Names of the observation channels, in order."""
        return (
            "wall", *self.propositions, "green key", "yellow key", "green lock", "yellow lock",
            "agent", "holding green key", "holding yellow key",
        )  # fmt: skip

    @property
    def letter_channels(self) -> tuple[int, ...]:
        return tuple(range(1, 1 + self.k))

    def generate_layout(self, rng: np.random.Generator) -> Layout:
        return room_layout(rng, self.size, self.m, self.k)

    def compile_layout(self, layout: Layout) -> tuple[np.ndarray, np.ndarray, int]:
        n = self.size
        if layout.shape != (n, n):
            raise ValueError(f"layout is {layout.shape}, this world is {n}x{n}")
        grid, walls = layout.letter_array(), layout.wall_array()
        if grid.min() < -1 or grid.max() >= self.k:
            raise ValueError(f"letter indices must be in -1..{self.k - 1}")
        if (walls & (grid >= 0)).any():
            raise ValueError("a letter lies in a wall")
        things: list[Cell] = [c for c in (*layout.keys, *layout.locks) if c is not None]
        for r, c in things:
            if walls[r, c] or grid[r, c] >= 0:
                raise ValueError(f"a key or lock at {(r, c)} shares its cell with a wall/letter")
        r, c = layout.agent
        if walls[r, c] or grid[r, c] >= 0 or (r, c) in things:
            raise ValueError(f"the agent must start on an empty cell, got {layout.agent}")
        return _compile(layout)

    def state_positions(self) -> np.ndarray:
        return self._positions

    def _install(self, b: int, layout: Layout) -> None:
        k = self.k
        base = np.zeros((k + 8, self.size, self.size), dtype=np.uint8)
        base[0] = layout.wall_array()
        base[1 : 1 + k] = layout.letter_array()[None] == np.arange(k)[:, None, None]
        for i in (GREEN, YELLOW):
            if layout.locks[i] is not None:
                base[(1 + k + 2 + i, *layout.locks[i])] = 1
        for held in range(4):
            view = base.copy()
            for i in (GREEN, YELLOW):
                if held >> i & 1:
                    view[k + 6 + i] = 1
                elif layout.keys[i] is not None:
                    view[(1 + k + i, *layout.keys[i])] = 1
            self._static[b * 4 + held] = view

    def _observe_global(self, states: np.ndarray) -> np.ndarray:
        b, s = np.divmod(states, self.num_states)
        obs = self._static[b * 4 + s % 4]
        pos = self._positions[s]
        obs[np.arange(len(states)), self.k + 5, pos[:, 0], pos[:, 1]] = 1
        return self._recentre(obs, pos) if self.egocentric else obs

    def _recentre(self, obs: np.ndarray, pos: np.ndarray) -> np.ndarray:
        """The map shifted so the agent sits at the centre of a (2n-1)^2 canvas; cells off the
        map read as wall. One gather for the whole batch."""
        n = self.size
        offs = np.arange(2 * n - 1) - (n - 1)
        rows = pos[:, :1] + offs  # (N, 2n-1) source row of each canvas row
        cols = pos[:, 1:] + offs
        inside = ((rows >= 0) & (rows < n))[:, :, None] & ((cols >= 0) & (cols < n))[:, None, :]
        idx = np.arange(len(obs))[:, None, None]
        out = obs[idx, :, rows.clip(0, n - 1)[:, :, None], cols.clip(0, n - 1)[:, None, :]]
        out = np.moveaxis(out, 3, 1) * inside[:, None]  # (N, C, 2n-1, 2n-1)
        out[:, 0] |= ~inside
        return out.astype(np.uint8)

    def _agent_view(self, b: int) -> tuple[Cell, tuple[bool, bool]]:
        s = int(self._state[b] - self._offset[b])
        r, c = self._positions[s]
        return (int(r), int(c)), (bool(s & 1), bool(s & 2))


class RoomEnv(GridWorldEnv):
    """## Description

    The Room world of the paper (Section 4.1, Figure 4(b)): a ``size x size`` map (default 9,
    outer walls included) split into four ``3 x 3`` rooms by a wall row and a wall column, each
    pair of neighbouring rooms joined by a one-cell corridor (a doorway) at a random place in
    their wall. Two random corridors are blocked by a green and a yellow lock. ``m = 8`` room
    cells hold one of ``k = 5`` letters; a green and a yellow key lie on two other room cells.
    Keys are not propositions: tasks are about letters only.

    ## Action Space

    ``Discrete(4)``: 0 up, 1 right, 2 down, 3 left. Moving into a wall leaves the agent in
    place (so the label under it repeats). Stepping on a key picks it up for the rest of the
    episode. Moving into a lock while holding its key opens it (the agent enters the doorway);
    without the key the lock acts as a wall. Keys are kept, so an opened lock stays open.

    ## Observation Space

    ``Box(0, 1, (k + 8, size, size), uint8)``, the full map (not egocentric); channels (see
    ``world.channels``): walls, one per letter, green key, yellow key (cleared once picked
    up), green lock, yellow lock, agent, and two constant planes: 1 while holding the green /
    the yellow key.

    ## Rewards

    None (0.0): rewards belong to the task. ``info["propositions"]`` is the frozenset of letters
    under the agent (at most one).

    ## Starting State

    A new random layout on every reset, the agent on an empty cell of a random room. Only
    layouts in which every lock can be opened and every letter reached are kept (checked by
    breadth-first search over cells and held keys; others are resampled).

    ## Episode End

    Never terminates; truncated at the registered ``max_episode_steps`` (100 for
    ``fdo/Room-v0``).

    ## Arguments

    ``size`` (9), ``m`` (8), ``k`` (5), ``propositions`` (custom names),
    ``max_episode_steps`` (100), ``render_mode`` (``"rgb_array"`` or ``"ansi"``).
    """

    world_cls = BatchedRoomWorld
