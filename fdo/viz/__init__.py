"""Pictures of episodes and learning curves."""

from fdo.viz.episode import draw_path

__all__ = ["draw_path"]
