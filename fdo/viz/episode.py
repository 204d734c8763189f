"""An episode as one picture: the layout with the agent's path drawn over it."""

from __future__ import annotations

import numpy as np

_PATH = np.array([220, 30, 30], dtype=np.float32)


def _segment(img: np.ndarray, a: tuple[float, float], b: tuple[float, float], width: int) -> None:
    n = int(max(abs(b[0] - a[0]), abs(b[1] - a[1]))) + 1
    for t in np.linspace(0.0, 1.0, n):
        r, c = int(a[0] + t * (b[0] - a[0])), int(a[1] + t * (b[1] - a[1]))
        img[max(0, r - width) : r + width + 1, max(0, c - width) : c + width + 1] = _PATH


def draw_path(frame: np.ndarray, cells: list[tuple[int, int]], grid: tuple[int, int]) -> np.ndarray:
    """``frame`` (H*px, W*px, 3) of a grid of ``grid`` cells; ``cells`` the agent's cells in order.

    Steps that wrap around the torus are drawn as two half-steps off the edges.
    """
    img = frame.copy()
    px = frame.shape[0] // grid[0]
    centre = [((r + 0.5) * px, (c + 0.5) * px) for r, c in cells]
    width = max(1, px // 12)
    for (r0, c0), (r1, c1), a, b in zip(cells, cells[1:], centre, centre[1:]):
        dr, dc = r1 - r0, c1 - c0
        if abs(dr) <= 1 and abs(dc) <= 1:
            _segment(img, a, b, width)
        else:  # wrapped: leave through one edge, come back through the other
            step = (
                -np.sign(dr) * px if abs(dr) > 1 else 0,
                -np.sign(dc) * px if abs(dc) > 1 else 0,
            )
            _segment(img, a, (a[0] + step[0] / 2, a[1] + step[1] / 2), width)
            _segment(img, (b[0] - step[0] / 2, b[1] - step[1] / 2), b, width)
    for r, c in cells[:1]:  # mark the start with a ring
        y, x = int((r + 0.5) * px), int((c + 0.5) * px)
        img[y - 2 * width : y + 2 * width + 1, x - 2 * width : x + 2 * width + 1] = _PATH
    return img.astype(np.uint8)
