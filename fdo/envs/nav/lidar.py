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


def decode_lidar(
    rings: np.ndarray, gain: float = 1.0, max_dist: float | None = None, alias: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Where the objects of each ring are, read back from the lidar alone: ``rings (..., N)`` to
    ``(points (..., N, 2), found (..., N))``, one candidate object per bin, in the robot frame.

    A bin that holds an object's own value is a local maximum of its ring (its neighbours get
    the aliased fractions ``alias * value`` and ``(1 - alias) * value``, never more), so peaks
    are objects: the distance inverts the value (``-ln(value) / gain``, or the linear form with
    ``max_dist``) and the angle within the bin is the alias, ``value[b+1] / value[b]`` and
    ``1 - value[b-1] / value[b]`` averaged (without aliasing, the bin's centre). Two objects of
    one colour in neighbouring bins read as the nearer one: the farther is hidden, as it is
    from the policy."""
    v = np.asarray(rings, dtype=np.float64)
    n = v.shape[-1]
    nxt, prv = np.roll(v, -1, axis=-1), np.roll(v, 1, axis=-1)
    found = (v > 1e-12) & (v >= nxt) & (v >= prv)
    safe = np.where(found, v, 1.0)
    if max_dist is None:
        dist = -np.log(np.minimum(safe, 1.0)) / gain
    else:
        dist = max_dist * (1.0 - safe)
    if alias:
        frac = np.clip(0.5 * (nxt / safe + 1.0 - prv / safe), 0.0, 1.0)
    else:
        frac = np.full_like(v, 0.5)
    angle = (np.arange(n) + frac) * (2 * np.pi / n)
    points = np.stack([dist * np.cos(angle), dist * np.sin(angle)], axis=-1)
    return points, found
