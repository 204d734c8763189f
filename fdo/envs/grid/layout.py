"""The `Layout` of one grid-world instance: everything that fixes it, so that an episode can be
re-created exactly, with its text form (the ``render_ansi`` picture) and its dict form (a
checkpoint's). `fdo.envs.grid.core` compiles a layout into an env's tables.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fdo.envs.grid import render

Cell = tuple[int, int]
#: Colours of keys and locks, indexed by colour id (a key opens the lock of the same id).
KEY_COLOURS = ("green", "yellow")


@dataclass(frozen=True)
class Layout:
    """Everything that fixes one world instance, so that an episode can be re-created exactly.

    ``letters[r][c]`` is the index into the world's ``propositions`` of the letter in cell
    ``(r, c)``, or -1 for none. ``walls`` is None for a world without walls. ``keys[i]`` and
    ``locks[i]`` are the cells of the key and the lock of colour ``KEY_COLOURS[i]`` (None if the
    layout has no such key or lock).
    """

    letters: tuple[tuple[int, ...], ...]
    agent: Cell
    walls: tuple[tuple[bool, ...], ...] | None = None
    keys: tuple[Cell | None, Cell | None] = (None, None)
    locks: tuple[Cell | None, Cell | None] = (None, None)

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.letters), len(self.letters[0])

    def letter_array(self) -> np.ndarray:
        return np.array(self.letters, dtype=np.int16)

    def wall_array(self) -> np.ndarray:
        if self.walls is None:
            return np.zeros(self.shape, dtype=bool)
        return np.array(self.walls, dtype=bool)

    @classmethod
    def from_arrays(
        cls,
        letters: np.ndarray,
        agent: Cell,
        walls: np.ndarray | None = None,
        keys: Sequence[Cell | None] = (None, None),
        locks: Sequence[Cell | None] = (None, None),
    ) -> Layout:
        def cell(x: Cell | None) -> Cell | None:
            return None if x is None else (int(x[0]), int(x[1]))

        return cls(
            letters=tuple(tuple(int(v) for v in row) for row in np.asarray(letters)),
            agent=(int(agent[0]), int(agent[1])),
            walls=None if walls is None else tuple(tuple(bool(v) for v in row) for row in walls),
            keys=(cell(keys[0]), cell(keys[1])),
            locks=(cell(locks[0]), cell(locks[1])),
        )

    @classmethod
    def from_text(
        cls, rows: Sequence[str], propositions: Sequence[str], legend: dict[str, str] | None = None
    ) -> Layout:
        """Read the ``render_ansi`` picture back: ``.`` empty, ``#`` wall, ``@`` agent,
        ``$``/``%`` green/yellow key, ``G``/``Y`` green/yellow lock, any other character a letter:
        ``legend[char]`` (default: the proposition whose name starts with that character)."""
        legend = legend or {name[0]: name for name in propositions}
        index = {ch: propositions.index(name) for ch, name in legend.items()}
        letters = np.full((len(rows), len(rows[0])), -1, dtype=np.int16)
        walls = np.zeros(letters.shape, dtype=bool)
        keys: list[Cell | None] = [None, None]
        locks: list[Cell | None] = [None, None]
        agent = None
        for r, row in enumerate(rows):
            if len(row) != letters.shape[1]:
                raise ValueError(f"row {r} has length {len(row)}, expected {letters.shape[1]}")
            for c, ch in enumerate(row):
                if ch == ".":
                    continue
                if ch == "#":
                    walls[r, c] = True
                elif ch == "@":
                    agent = (r, c)
                elif ch in render.KEY_CHARS:
                    keys[render.KEY_CHARS.index(ch)] = (r, c)
                elif ch in render.LOCK_CHARS:
                    locks[render.LOCK_CHARS.index(ch)] = (r, c)
                elif ch in index:
                    letters[r, c] = index[ch]
                else:
                    raise ValueError(f"unknown character {ch!r} at row {r}, column {c}")
        if agent is None:
            raise ValueError("the picture has no agent '@'")
        has_walls = walls.any() or any(keys) or any(locks)
        return cls.from_arrays(letters, agent, walls if has_walls else None, keys, locks)


def layout_from_dict(d: dict) -> Layout:
    """The inverse of ``dataclasses.asdict(layout)``."""

    def cell(x):
        return None if x is None else (int(x[0]), int(x[1]))

    return Layout(
        letters=tuple(tuple(int(v) for v in row) for row in d["letters"]),
        agent=cell(d["agent"]),
        walls=None if d["walls"] is None else tuple(tuple(bool(v) for v in r) for r in d["walls"]),
        keys=(cell(d["keys"][0]), cell(d["keys"][1])),
        locks=(cell(d["locks"][0]), cell(d["locks"][1])),
    )
