"""The world seam: what learners, the planner and the evaluation ask of a world.

A world is a batch of ``num_envs`` independent copies stepped together (state along axis 0).
Everything above ``fdo.envs`` speaks to `BatchedWorld`. The evaluation, which re-creates every
episode from its layout, needs `ReplayableWorld`; the exact oracle (optimality scores, the
planner's kappa calibration, Figure 10's value maps) needs `ExactWorld`, which a continuous world
(MuJoCo, Box actions) does not provide: it is a `ContinuousWorld` (the robot's senses for the
shield, its failures, the yardstick's bound). `BatchedGridWorld` is an `ExactWorld`,
`fdo.envs.nav.world.NavWorld` a `ContinuousWorld`.

Labels are the link to the logic: ``step`` returns, per env, the *set* of propositions that
hold after the step as an int64 bit mask (bit ``i``: ``propositions[i]``; 0: none;
`fdo.envs.labels`). The grid worlds and the zone worlds set at most one bit. See docs/envs.md,
"Adding a world".
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np


@runtime_checkable
class BatchedWorld(Protocol):
    action_kind: ClassVar[str]
    """``"discrete"`` (a ``Discrete`` action per env) or ``"box"`` (a vector): which learner of
    `fdo.agents.LEARNERS` trains in it."""
    num_envs: int
    propositions: tuple[str, ...]
    """The world's symbols; a task formula may use these names only."""
    # a world whose steps may hold several propositions at once sets ``single_label = False``
    # (FlatWorld): its tasks' automata then read every subset as an event; absent means True.
    # It may also name ``label_sets``, the sets of propositions that can hold together (its
    # option agents get a subgoal for each set of two or more: docs/agent.md, "Subgoals of
    # several propositions"); absent means any, and no such subgoal.
    observation_shape: tuple[int, ...]
    """Shape of one env's observation (``observe()`` returns ``(num_envs, *shape)``)."""
    binary_observations: bool
    """Observations are 0/1 (replay stores them as bits); False for any other values."""
    max_episode_steps: int
    """Advice for the task layer and the learners, which end episodes; the batch never does."""

    @property
    def observation_space(self) -> gym.Space:
        """One env's observation space."""

    @property
    def action_space(self) -> gym.Space:
        """One env's action space (``Discrete`` in the grid worlds, ``Box`` for robots)."""

    def reset(self, seed: int | None = None) -> np.ndarray:
        """New episodes in every env, all randomness from ``seed``; the observations."""

    def reset_where(self, mask: np.ndarray) -> np.ndarray:
        """New episodes in the envs of ``mask``; the observations of all envs."""

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Act in every env: (observations, labels (num_envs,) int64 masks, 0 for none)."""

    def observe(self) -> np.ndarray: ...

    def labels(self) -> np.ndarray:
        """The label mask of every env's current state."""

    def state_dict(self) -> dict:
        """Everything that fixes the batch's future, as plain data (a training checkpoint)."""

    def load_state_dict(self, state: dict) -> None: ...

    def render_rgb(self, b: int = 0) -> np.ndarray:
        """A picture of env ``b`` (for episode GIFs)."""


@runtime_checkable
class ReplayableWorld(BatchedWorld, Protocol):
    """A world whose episodes can be re-created from their layout: what `fdo eval`, `fdo solve
    --replay` and `fdo.solve` need."""

    def reset(self, seed: int | None = None, layouts: Sequence | None = None) -> np.ndarray:
        """As `BatchedWorld.reset`, or on the given fixed layouts (one per env)."""

    def get_layout(self, b: int):
        """What fixes env ``b``'s instance, to re-create an episode exactly."""

    def render_ansi(self, b: int = 0) -> str:
        """Env ``b`` as text (``fdo solve`` prints it)."""

    def close(self) -> None:
        """Release what the batch holds (a MuJoCo world's models)."""


@runtime_checkable
class ExactWorld(ReplayableWorld, Protocol):
    """A world whose every env, once its layout is fixed, is a finite deterministic MDP."""

    n_actions: int

    def tabular(self, b: int):
        """Env ``b``'s MDP as a `fdo.envs.grid.core.TabularModel`, for the exact oracle."""


@runtime_checkable
class ContinuousWorld(ReplayableWorld, Protocol):
    """A robot world with Box actions (Navigation): what the continuous planner and its
    evaluation read beyond `ReplayableWorld`."""

    def senses(self):
        """What the robot observes of itself and the zones, read back from its observation
        (`fdo.envs.nav.senses.NavSenses`: body velocity, lidar rings, pose, radius, boundary),
        for the planner's shield."""

    def failed(self) -> np.ndarray:
        """``(num_envs,)`` bool: the envs whose robot left a bounded world this step."""

    def robot_xy(self) -> np.ndarray:
        """``(num_envs, 2)``: every robot's world-frame position (metres)."""

    def step_lower_bound(self, sequences: Sequence[Sequence[tuple[str, ...]]], b: int = 0):
        """A lower bound on the steps env ``b`` needs to meet any of ``sequences`` (each a
        list of subgoals, each subgoal the tuple of propositions whose zones reach it), or
        None if none can be met: the yardstick of a continuous world's optimality."""
