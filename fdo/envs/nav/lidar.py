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
    dx = points[..., 0] - robot_pos[:, None, 0]
    dy = points[..., 1] - robot_pos[:, None, 1]
    dz = -robot_pos[:, None, 2]
    m = robot_mat[:, None]
    ex = dx * m[..., 0, 0] + dy * m[..., 1, 0] + dz * m[..., 2, 0]
    ey = dx * m[..., 0, 1] + dy * m[..., 1, 1] + dz * m[..., 2, 1]
    return np.stack([ex, ey], axis=-1)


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
    B, Z = groups.shape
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
    # Each object's contribution to every bin: (B, Z, N), zero outside its bin and neighbours
    # (three distinct bins, since N >= 3).
    contrib = np.zeros((B, Z, num_bins))
    flat = contrib.reshape(-1)
    base = np.arange(B * Z).reshape(B, Z) * num_bins
    if alias:
        flat[base + (bins + 1) % num_bins] = frac * value
        flat[base + (bins - 1) % num_bins] = (1 - frac) * value
    flat[base + bins] = value
    if Z % num_groups == 0 and (groups == np.arange(Z) // (Z // num_groups)).all():
        # The usual case: every world's zones sorted by colour, the same number of each.
        return contrib.reshape(B, num_groups, Z // num_groups, num_bins).max(axis=2)
    out = np.zeros((B, num_groups, num_bins))
    for g in range(num_groups):  # over colours (a handful), not worlds or zones
        out[:, g] = np.where((groups == g)[..., None], contrib, 0.0).max(axis=1)
    return out
