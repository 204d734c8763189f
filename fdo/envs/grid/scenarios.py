"""The paper's motivating examples (Figures 1 and 2) as fixed layouts.

Each `Scenario` is a layout on which reaching the first subgoal by its own shortest path (the
myopic option) is strictly longer than the optimum; ``optimal_steps``, ``optimal_actions``
and ``myopic_steps`` are what `fdo.envs.grid.oracle` computes (``tests/envs/test_scenarios.py``
checks that it still does). Use ``scenario.make_world()`` or ``world.reset(layouts=[...])``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from fdo.envs.grid.core import BatchedGridWorld, Layout
from fdo.envs.registry import make_batch


@dataclass(frozen=True)
class Scenario:
    """A fixed layout, its task and its known optimum.

    ``world_kwargs`` are the overrides of ``env_id`` that the layout needs (its letter names,
    grid size); ``picture`` is the layout in `Layout.from_text` form.
    """

    name: str
    env_id: str
    layout: Layout
    task: str
    optimal_steps: int
    myopic_steps: int
    optimal_actions: tuple[int, ...]
    world_kwargs: dict[str, Any] = field(default_factory=dict)
    description: str = ""

    def make_world(self, num_envs: int = 1) -> BatchedGridWorld:
        """A batch of ``num_envs`` copies of this layout, reset and ready to step."""
        world = make_batch(self.env_id, num_envs, **self.world_kwargs)
        world.reset(layouts=[self.layout] * num_envs)
        return world


_FIG2_NAMES = ("wood", "diamond", "ax")
_FIG2 = [
    "...w.d.",
    ".......",
    ".......",
    ".w.@...",
    ".......",
    ".......",
    ".....a.",
]

_FIG1_NAMES = ("red", "blue")
_FIG1 = [
    "#########",
    "#@..#..r#",
    "#.......#",
    "#.$.#...#",
    "######G##",
    "#...#...#",
    "#...#.b.#",
    "#...#...#",
    "#########",
]

SCENARIOS: dict[str, Scenario] = {
    "figure2": Scenario(
        name="figure2",
        env_id="fdo/Letter-v0",
        layout=Layout.from_text(_FIG2, _FIG2_NAMES),
        task="wood ; diamond ; ax",
        optimal_steps=6,
        myopic_steps=9,
        optimal_actions=(0, 0, 0, 1, 1, 0),
        world_kwargs=dict(n=7, m=4, propositions=_FIG2_NAMES),
        description=(
            "Figure 2 on the 7x7 torus, letters wood (w), diamond (d), ax (a): the nearer wood "
            "(2 steps left) is the wrong one; the wood 3 steps up lies next to the diamond and "
            "the ax. Optimal 3 + 2 + 1 = 6 steps, myopic 2 + 6 + 1 = 9."
        ),
    ),
    "figure1": Scenario(
        name="figure1",
        env_id="fdo/Room-v0",
        layout=Layout.from_text(_FIG1, _FIG1_NAMES),
        task="red ; blue",
        optimal_steps=16,
        myopic_steps=24,
        optimal_actions=(1, 2, 2, 0, 1, 1, 1, 0, 1, 1, 2, 2, 3, 2, 2, 2),
        world_kwargs=dict(m=2, propositions=_FIG1_NAMES),
        description=(
            "Figure 1 in the 9x9 Room world: the robot starts in room 1 (top left) with the "
            "green key ($); the red ball (r) is in room 2 (top right), the blue ball (b) in "
            "room 3 (bottom right) behind the green lock (G). Picking up the key on the way "
            "takes 16 steps; going to red first and back for the key takes 8 + 16 = 24."
        ),
    ),
}
