"""Safety Gym's pseudo-lidar, batched: one ring of bins per colour, computed in NumPy at once
for every world and zone (no Python loop over worlds or zones).

For an object at ``ego`` (its offset from the robot, turned into the robot's frame), Safety Gym
takes ``angle = arg(ego) mod 2 pi`` (counter-clockwise from the robot's +x), the bin
``floor(angle / (2 pi / N))`` and the value ``exp(-gain * |ego|)`` (or, with a ``max_dist``,
``max(0, max_dist - |ego|) / max_dist``). A bin keeps the largest value over the objects of its
kind. With aliasing, ``alias = (angle - bin_angle) / bin_size`` in [0, 1) and the next bin
(counter-clockwise) gets ``alias * value``, the previous one ``(1 - alias) * value``, both
max-combined. As written there, the split is asymmetric: an object exactly on a bin's lower
edge puts its full value into that bin *and* the one before it.

One guard that Safety Gym lacks: an angle a hair below 0 wraps to exactly ``2 pi`` in floating
point, which would index bin ``N``; it is taken as bin 0 with alias 0 (its limit from above).
"""

from __future__ import annotations

import numpy as np


def ego_xy(robot_pos: np.ndarray, robot_mat: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points ``(B, Z, 2)`` (on the floor, z = 0) seen from robots at ``robot_pos (B, 3)`` with
    body rotations ``robot_mat (B, 3, 3)``: ``((p - pos) @ mat)[:2]``, Safety Gym's ``ego_xy``
    (the floor point's height relative to the robot enters through a tilted Car's frame)."""
    offset = np.empty(points.shape[:-1] + (3,))
    offset[..., :2] = points - robot_pos[:, None, :2]
    offset[..., 2] = -robot_pos[:, None, 2]
    return np.einsum("bzi,bij->bzj", offset, robot_mat[:, :, :2])


def pseudo_lidar(
    ego: np.ndarray,
    groups: np.ndarray,
    num_groups: int,
    num_bins: int = 16,
    gain: float = 1.0,
    max_dist: float | None = None,
    alias: bool = True,
) -> np.ndarray:
    """``(B, num_groups, num_bins)`` lidar of objects at ``ego (B, Z, 2)`` (robot frame); object
    ``z`` of world ``b`` belongs to group ``groups[b, z]`` (-1: no object in that slot)."""
    B = ego.shape[0]
    x, y = ego[..., 0], ego[..., 1]
    dist = np.hypot(x, y)
    angle = np.arctan2(y, x) % (2 * np.pi)
    bin_size = 2 * np.pi / num_bins
    bins = (angle / bin_size).astype(np.int64)
    frac = np.clip((angle - bins * bin_size) / bin_size, 0.0, 1.0)
    wrapped = bins >= num_bins
    bins[wrapped] = 0
    frac[wrapped] = 0.0
    if max_dist is None:
        value = np.exp(-gain * dist)
    else:
        value = np.maximum(0.0, max_dist - dist) / max_dist
    # Each object's contribution to every bin: (B, Z, N), zero outside its bin and neighbours.
    offset = (np.arange(num_bins) - bins[..., None]) % num_bins
    contrib = np.where(offset == 0, value[..., None], 0.0)
    if alias:
        contrib = np.where(offset == 1, (frac * value)[..., None], contrib)
        contrib = np.where(offset == num_bins - 1, ((1 - frac) * value)[..., None], contrib)
    out = np.zeros((B, num_groups, num_bins))
    for g in range(num_groups):  # over colours (a handful), not worlds or zones
        out[:, g] = np.where((groups == g)[..., None], contrib, 0.0).max(axis=1)
    return out
