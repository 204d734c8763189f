"""Pictures of episodes and learning curves."""

from fdo.viz.curves import plot_grid
from fdo.viz.episode import draw_path

__all__ = ["draw_path", "plot_grid"]
