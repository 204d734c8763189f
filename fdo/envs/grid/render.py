"""Text and RGB pictures of a `Layout` with the agent in it (shared by every world)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from fdo.envs.grid.core import Cell, Layout

KEY_CHARS = ("$", "%")  # green, yellow key
LOCK_CHARS = ("G", "Y")  # green, yellow lock
AGENT_CHAR = "@"
WALL_CHAR = "#"
EMPTY_CHAR = "."

_BACKGROUND = (245, 245, 245)
_GRID = (210, 210, 210)
_WALL = (90, 90, 90)
_AGENT = (220, 30, 30)
_KEY_RGB = ((40, 170, 60), (230, 190, 20))
_LETTER_RGB = (
    (31, 119, 180), (255, 127, 14), (148, 103, 189), (140, 86, 75), (227, 119, 194),
    (23, 190, 207), (188, 189, 34), (127, 127, 127), (174, 199, 232), (255, 187, 120),
    (152, 223, 138), (197, 176, 213),
)  # fmt: skip

# 3x5 capital glyphs; a letter cell shows the first character of its proposition's name.
_GLYPHS = dict(
    zip(
        "abcdefghijklmnopqrstuvwxyz",
        """.#. #.# ### #.# #.#|##. #.# ##. #.# ##.|.## #.. #.. #.. .##|##. #.# #.# #.# ##.|
### #.. ##. #.. ###|### #.. ##. #.. #..|.## #.. #.# #.# .##|#.# #.# ### #.# #.#|
### .#. .#. .#. ###|..# ..# ..# #.# .#.|#.# #.# ##. #.# #.#|#.. #.. #.. #.. ###|
#.# ### ### #.# #.#|##. #.# #.# #.# #.#|.#. #.# #.# #.# .#.|##. #.# ##. #.. #..|
.#. #.# #.# ##. .##|##. #.# ##. #.# #.#|.## #.. .#. ..# ##.|### .#. .#. .#. .#.|
#.# #.# #.# #.# ###|#.# #.# #.# #.# .#.|#.# #.# ### ### #.#|#.# #.# .#. #.# #.#|
#.# #.# .#. .#. .#.|### ..# .#. #.. ###""".replace("\n", "").split("|"),
        strict=True,
    )
)


def _glyph(ch: str) -> np.ndarray:
    rows = _GLYPHS.get(ch.lower(), "### #.# #.# #.# ###").split()
    return np.array([[c == "#" for c in row] for row in rows], dtype=bool)


def text_rows(
    layout: Layout,
    propositions: Sequence[str],
    agent: Cell | None = None,
    held: tuple[bool, bool] = (False, False),
) -> list[str]:
    """One character per cell (see `Layout.from_text`): walls, letters, locks, the keys not
    held and the agent; without ``agent`` the bare layout (a value heat map's)."""
    letters = layout.letter_array()
    walls = layout.wall_array()
    rows = []
    for r in range(letters.shape[0]):
        row = []
        for c in range(letters.shape[1]):
            ch = WALL_CHAR if walls[r, c] else EMPTY_CHAR
            if letters[r, c] >= 0:
                ch = propositions[letters[r, c]][0]
            for i in range(2):
                if layout.locks[i] == (r, c):
                    ch = LOCK_CHARS[i]
                if layout.keys[i] == (r, c) and not held[i]:
                    ch = KEY_CHARS[i]
            if (r, c) == agent:
                ch = AGENT_CHAR
            row.append(ch)
        rows.append("".join(row))
    return rows


def ansi(layout: Layout, agent: Cell, held: tuple[bool, bool], propositions: Sequence[str]) -> str:
    """One character per cell (`text_rows`), plus a legend line for long names."""
    rows = text_rows(layout, propositions, agent, held)
    under = int(layout.letter_array()[agent])
    notes = []
    if any(len(p) > 1 for p in propositions):
        notes.append(" ".join(f"{p[0]}={p}" for p in propositions))
    if under >= 0:
        notes.append(f"agent on {propositions[under]}")
    if any(held):
        notes.append(
            "holding "
            + ", ".join(k for k, h in zip(("green", "yellow"), held, strict=True) if h)
            + " key"
        )
    return "\n".join(rows + notes) + "\n"


def rgb(
    layout: Layout, agent: Cell, held: tuple[bool, bool], propositions: Sequence[str], px: int = 24
) -> np.ndarray:
    """``(H * px, W * px, 3)`` uint8 picture: walls grey, letters coloured squares with their
    initial, keys small squares, locks coloured bars, the agent a red disc."""
    letters = layout.letter_array()
    walls = layout.wall_array()
    H, W = letters.shape
    img = np.empty((H * px, W * px, 3), dtype=np.uint8)
    img[:] = _BACKGROUND
    yy, xx = np.mgrid[0:px, 0:px]
    disc = (yy - (px - 1) / 2) ** 2 + (xx - (px - 1) / 2) ** 2 <= (px * 0.3) ** 2
    scale = max(1, px // 8)
    for r in range(H):
        for c in range(W):
            cell = img[r * px : (r + 1) * px, c * px : (c + 1) * px]
            cell[0, :] = cell[:, 0] = _GRID
            if walls[r, c]:
                cell[:] = _WALL
            lab = int(letters[r, c])
            if lab >= 0:
                cell[2:-2, 2:-2] = _LETTER_RGB[lab % len(_LETTER_RGB)]
                g = np.kron(_glyph(propositions[lab][0]), np.ones((scale, scale), dtype=bool))
                top, left = (px - g.shape[0]) // 2, (px - g.shape[1]) // 2
                cell[top : top + g.shape[0], left : left + g.shape[1]][g] = (255, 255, 255)
            for i in range(2):
                if layout.locks[i] == (r, c):
                    cell[:] = _WALL
                    cell[px // 4 : -(px // 4), 1:-1] = _KEY_RGB[i]
                if layout.keys[i] == (r, c) and not held[i]:
                    cell[px // 3 : -(px // 3), px // 3 : -(px // 3)] = _KEY_RGB[i]
    ar, ac = agent
    img[ar * px : (ar + 1) * px, ac * px : (ac + 1) * px][disc] = _AGENT
    return img
