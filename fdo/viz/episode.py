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


def episode_figure(
    picture: np.ndarray,
    title: str,
    legend: dict[str, tuple[int, int, int]] | None = None,
    start: tuple[float, float] | None = None,
    end: tuple[float, float] | None = None,
    inches: float = 6.4,
) -> np.ndarray:
    """``picture`` as a figure a person can read: scaled up to about ``inches`` * 100 px, the
    task as its title (wrapped), the start and end marked (pixel (row, col) of ``picture``) and
    a legend of the ``legend`` colours (e.g. a Navigation world's zone colours). RGB uint8."""
    import textwrap

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(inches, inches + 0.8), dpi=100)
    ax.imshow(picture, interpolation="nearest")
    ax.set_axis_off()
    ax.set_title("\n".join(textwrap.wrap(title, 60)), fontsize=11)
    handles = [Patch(color=np.array(c) / 255, label=name) for name, c in (legend or {}).items()]
    for where, marker, colour, label in ((start, "o", "#1a9850", "start"), (end, "X", "k", "end")):
        if where is not None:
            ax.plot(where[1], where[0], marker, ms=12, mfc="none" if marker == "o" else colour,
                    mec=colour, mew=2.5)  # fmt: skip
            handles.append(Line2D([], [], marker=marker, ls="", color=colour, label=label,
                                  mfc="none" if marker == "o" else colour, mew=2))  # fmt: skip
    if handles:
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.01),
                  ncol=min(len(handles), 6), frameon=False, fontsize=9)  # fmt: skip
    fig.tight_layout()
    fig.canvas.draw()
    out = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return out


def controller_frames(world, act, steps: int, every: int = 4, size: int = 256, stop=None):
    """Frames of world 0 of ``world`` driven by ``act()`` (the batch's actions) for up to
    ``steps`` steps, one every ``every`` steps (and the first and last), ``size`` pixels square;
    ``stop()`` true ends it early."""
    frames = [world.render_rgb(0, size=size)]
    for t in range(steps):
        world.step(act())
        if t % every == every - 1:
            frames.append(world.render_rgb(0, size=size))
        if stop is not None and stop():
            break
    frames.append(world.render_rgb(0, size=size))
    return frames
