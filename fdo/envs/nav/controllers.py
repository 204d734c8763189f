"""Two reference controllers for a `BatchedNavWorld`: random, and scripted go-to-zone.

The scripted one proves the physics and units: it turns towards the nearest zone of its
current colour and drives, and moves on to the next colour of its list once inside.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fdo.envs.nav.world import BatchedNavWorld


def random_actions(rng: np.random.Generator, num_envs: int) -> np.ndarray:
    """Uniform actions in [-1, 1], ``(num_envs, 2)``."""
    return rng.uniform(-1.0, 1.0, size=(num_envs, 2))


class GoToZone:
    """Visit zones of ``colours`` in turn, each time the nearest one of that colour.

    Point: forward force ``cos(error)`` (none while facing away), turn ``gain * error``.
    Car: the same forward and turn, mixed into the two wheels.
    ``stage[b]`` counts the colours env ``b`` has reached so far.
    """

    def __init__(self, world: BatchedNavWorld, colours: Sequence[str], gain: float = 2.0):
        unknown = [c for c in colours if c not in world.propositions]
        if unknown or not colours:
            raise ValueError(f"colours must be among {world.propositions}, got {list(colours)}")
        self.world = world
        self.targets = np.array([world.propositions.index(c) for c in colours])
        self.gain = float(gain)
        self.stage = np.zeros(world.num_envs, dtype=np.int64)

    def reset(self, mask: np.ndarray | None = None) -> None:
        self.stage[slice(None) if mask is None else np.asarray(mask, dtype=bool)] = 0

    @property
    def done(self) -> np.ndarray:
        return self.stage >= len(self.targets)

    def __call__(self) -> np.ndarray:
        """The actions ``(B, 2)`` for the world's current states (call after each step)."""
        w = self.world
        current = self.targets[np.minimum(self.stage, len(self.targets) - 1)]
        reached = ((w.labels() >> current) & 1).astype(bool) & ~self.done  # the colour index
        self.stage += reached
        current = self.targets[np.minimum(self.stage, len(self.targets) - 1)]
        centres, groups = w.zones()
        offset = centres - w.robot_xy()[:, None]
        dist = np.hypot(offset[..., 0], offset[..., 1])
        dist[groups != current[:, None]] = np.inf
        nearest = dist.argmin(axis=1)
        goal = offset[np.arange(w.num_envs), nearest]
        error = np.arctan2(goal[:, 1], goal[:, 0]) - w.headings()
        error = (error + np.pi) % (2 * np.pi) - np.pi
        forward = np.clip(np.cos(error), 0.0, 1.0)
        turn = np.clip(self.gain * error, -1.0, 1.0)
        if w.robot.free_joint:  # the Car: ctrl (1, -1) spins it counter-clockwise
            actions = np.stack([forward + turn, forward - turn], axis=1)
        else:
            actions = np.stack([forward, turn], axis=1)
        actions[self.done] = 0.0
        return np.clip(actions, -1.0, 1.0)
