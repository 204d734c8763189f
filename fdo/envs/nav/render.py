"""Top-down pictures of a Navigation world, rasterised in NumPy (no GL, no MuJoCo renderer)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fdo.envs.nav.layout import NavLayout

#: RGB of the zone colours by name; an unknown name is drawn grey.
COLOURS = {
    "green": (40, 170, 60),
    "yellow": (235, 195, 20),
    "blue": (40, 90, 220),
    "magenta": (200, 40, 200),
    "cyan": (20, 190, 200),
    "red": (215, 40, 40),
    "black": (30, 30, 30),
    "white": (255, 255, 255),
    "orange": (245, 130, 20),
    "purple": (120, 50, 170),
}
_BACKGROUND = np.array((236, 236, 230), dtype=np.float64)
_EDGE = np.array((70, 70, 70), dtype=np.float64)
_ROBOT = np.array((200, 30, 30), dtype=np.float64)
_TRAIL = np.array((90, 90, 110), dtype=np.float64)
_BOUNDARY = np.array((230, 110, 110), dtype=np.float64)


def rgb(
    layout: NavLayout,
    propositions: Sequence[str],
    robot: np.ndarray,
    heading: float,
    trail: np.ndarray,
    half: float,
    walls: float | None = None,
    boundary: float | None = None,
    size: int = 256,
) -> np.ndarray:
    """``(size, size, 3)`` uint8: the square ``±half`` seen from above, +y up."""
    px = size / (2 * half)
    centres = (np.arange(size) + 0.5) / px - half
    X, Y = np.meshgrid(centres, -centres)  # row 0 is the top (+y)
    img = np.broadcast_to(_BACKGROUND, (size, size, 3)).copy()
    ring = 1.0 / px
    for (cx, cy), c in zip(layout.zones, layout.colours):
        d = np.hypot(X - cx, Y - cy)
        fill = np.array(COLOURS.get(propositions[c], (150, 150, 150)), dtype=np.float64)
        img[d <= layout.radius] = 0.35 * img[d <= layout.radius] + 0.65 * fill
        img[np.abs(d - layout.radius) <= ring] = _EDGE
    for line, colour in ((walls, _EDGE), (boundary, _BOUNDARY)):
        if line is not None:
            on = (np.abs(np.abs(X) - line) <= 1.5 * ring) & (np.abs(Y) <= line + 1.5 * ring)
            on |= (np.abs(np.abs(Y) - line) <= 1.5 * ring) & (np.abs(X) <= line + 1.5 * ring)
            img[on] = colour
    if len(trail) > 1:
        # Sample each segment densely enough to leave no gaps between pixels.
        seg = np.diff(trail, axis=0)
        steps = np.maximum(1, np.ceil(np.hypot(*seg.T) * px * 2).astype(int))
        t = np.concatenate([np.arange(k) / k for k in steps])
        start = np.repeat(trail[:-1], steps, axis=0)
        pts = start + np.repeat(seg, steps, axis=0) * t[:, None]
        _dots(img, pts, px, half, _TRAIL)
    x, y = float(robot[0]), float(robot[1])
    img[np.hypot(X - x, Y - y) <= 0.1] = _ROBOT
    tip = np.linspace(0.0, 0.25, 16)[:, None] * np.array([np.cos(heading), np.sin(heading)])
    _dots(img, tip + (x, y), px, half, np.zeros(3), radius=1)
    return img.clip(0, 255).astype(np.uint8)


def _dots(
    img: np.ndarray, pts: np.ndarray, px: float, half: float, colour, radius: int = 0
) -> None:
    size = img.shape[0]
    cols = np.floor((pts[:, 0] + half) * px).astype(int)
    rows = np.floor((half - pts[:, 1]) * px).astype(int)
    for dr in range(-radius, radius + 1):
        for dc in range(-radius, radius + 1):
            r, c = rows + dr, cols + dc
            ok = (r >= 0) & (r < size) & (c >= 0) & (c < size)
            img[r[ok], c[ok]] = colour


def ansi(
    layout: NavLayout, propositions: Sequence[str], robot: np.ndarray, half: float, cells: int = 27
) -> str:
    """A ``cells x cells`` character map: a zone is its colour's first letter, ``@`` the robot."""
    cell = 2 * half / cells
    centres = (np.arange(cells) + 0.5) * cell - half
    X, Y = np.meshgrid(centres, -centres)
    chars = np.full((cells, cells), ".", dtype="<U1")
    for (cx, cy), c in zip(layout.zones, layout.colours):
        chars[np.hypot(X - cx, Y - cy) <= max(layout.radius, cell / 2)] = propositions[c][0]
    r = int(np.clip((half - robot[1]) / cell, 0, cells - 1))
    c = int(np.clip((robot[0] + half) / cell, 0, cells - 1))
    chars[r, c] = "@"
    return "".join("".join(row) + "\n" for row in chars)
