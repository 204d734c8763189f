"""The Gymnasium face of FlatWorld: the same code with ``num_envs = 1``."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from fdo.envs.flat.world import BatchedFlatWorld
from fdo.envs.single import OneWorldEnv


class FlatEnv(OneWorldEnv):
    """DeepLTL's FlatWorld: a point in the square [-2, 2]² among nine coloured circles.

    ## Description
    Seven colours (aqua, blue, green, magenta, orange, red, yellow) are the propositions; a
    colour holds while the agent is strictly inside one of its circles. Circles overlap, so
    ``info["propositions"]`` (the frozenset of colours that hold) may name several at once:
    13 sets occur (`fdo.envs.flat.ASSIGNMENTS`). The circles are fixed; every episode starts at
    a uniform position where no colour holds (docs/envs.md, "FlatWorld").

    ## Action space
    `Discrete(9)`: 0 up, 1 right, 2 down, 3 left, 4 up-right, 5 down-right, 6 up-left,
    7 down-left, 8 stay; a step moves 0.08 (diagonals too).

    ## Observation space
    `Box(-2.08, 2.08, (2,), float32)`: the position (x, y); beyond ±2 only on the step that
    leaves the square.

    ## Rewards and episode end
    The world gives reward 0.0; tasks and their rewards come from the task layer. The episode
    terminates when the agent leaves the square (`info["out_of_bounds"]`, a failure; DeepLTL
    pays -1 there); the time limit is the registered `max_episode_steps` (500).

    ## Arguments
    `render_mode` (`"rgb_array"` or `"ansi"`). `reset(options={"layout": layout})` starts at a
    given `FlatLayout`.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "ansi"], "render_fps": 10}
    world_cls = BatchedFlatWorld

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r}; expected 0..{self.world.n_actions - 1}")
        obs, _ = self.world.step(np.array([action], dtype=np.int64))
        info = self._info()
        return obs[0], 0.0, info["out_of_bounds"], False, info
