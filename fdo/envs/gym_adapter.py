"""Your own Gymnasium env as an fdo world: `GymBatch` (docs/envs.md, "Your own world").

``fdo train --env my_module:MyEnv-v0`` trains on any registered Gymnasium env that says which
propositions it has and which of them hold after every reset and step:

- ``env.unwrapped.propositions``: the names a task may use (a sequence of ``[a-z_][a-z0-9_]*``
  names, at most 62), or the ``propositions=`` keyword of `GymBatch` / ``make_batch``;
- ``info["propositions"]``: the names true in the state entered, a set or list (empty: none),
  in the info of ``reset`` and of every ``step``; at most one unless the env sets
  ``single_label = False`` (then tasks read every subset as an event), and the env may name
  ``label_sets``, the sets that can hold together (a subgoal for each of two or more);
- a ``Discrete`` action space (DQN options) or a ``Box`` vector (PPO options; fdo acts in
  ``[-1, 1]`` per dimension, mapped onto the Box's bounds where they are finite) and an
  observation space Gymnasium can flatten (``Box``, ``Discrete``, ``MultiBinary``, ``Dict``,
  ...): the nets read the flattened float32 vector through an MLP (`fdo.nets.perception`);
- an episode limit: the registered ``max_episode_steps`` or the keyword.

An episode's *layout* is the seed its env was reset with: replaying an episode is resetting with
that seed (the env must draw all its randomness from it). When the wrapped env terminates or
truncates on its own, that env stands still (label 0, the same observation) until it is reset,
and `failed` reports it: the task layer ends the episode there as a failure. There is no exact
optimum to score steps against, so no optimality is reported for such a world.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import gymnasium as gym
import numpy as np

from fdo.envs.batching import fixed_layouts, reset_mask
from fdo.envs.labels import MAX_PROPOSITIONS, symbols_of

DOCS = "docs/envs.md, 'Your own world'"
PLACEHOLDER_SIZE = 64
"""Side of the plain picture `GymBatch.render_rgb` draws for an env without rgb_array render."""


class GymBatch:
    """``num_envs`` copies of ``gymnasium.make(env_id, **kwargs)`` as a `ReplayableWorld`.

    ``env_id`` may be Gymnasium's ``"module:Id"`` (the module is imported first and registers
    ``Id``). ``propositions`` (default: the env's ``unwrapped.propositions``) and
    ``max_episode_steps`` (default: its registered limit; given, it is passed to
    ``gymnasium.make`` too, so the env's own time limit agrees) as in the module docstring.
    Every problem with the env is a ValueError naming ``env_id`` and what is missing.
    """

    binary_observations = False
    restarts_episodes = True
    """A user env cannot be saved mid-episode: a training checkpoint holds the envs' layout seeds
    and step counts, and a resumed run starts those episodes again (`load_state_dict`)."""

    def __init__(
        self,
        env_id: str,
        num_envs: int = 1,
        propositions: Sequence[str] | None = None,
        max_episode_steps: int | None = None,
        **kwargs,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        self.env_id = str(env_id)
        self.num_envs = int(num_envs)
        if max_episode_steps is not None:
            kwargs["max_episode_steps"] = int(max_episode_steps)
        self.envs = [self._make(kwargs) for _ in range(self.num_envs)]
        env = self.envs[0]
        self._obs_space = env.observation_space
        self._act_space = env.action_space
        self._check_spaces()
        self.propositions = self._propositions(env, propositions)
        self.single_label = bool(getattr(env.unwrapped, "single_label", True))
        self.label_sets = self._label_sets(getattr(env.unwrapped, "label_sets", None))
        limit = max_episode_steps or (env.spec.max_episode_steps if env.spec else None)
        if not limit or limit < 1:
            raise ValueError(
                f"{self.env_id} has no episode limit: register it with max_episode_steps=N "
                f"(gymnasium.register) or pass max_episode_steps ({DOCS})"
            )
        self.max_episode_steps = int(limit)
        B, dim = self.num_envs, self.observation_shape[0]
        self.rng = np.random.default_rng()
        self._fixed: list[int] | None = None
        self._seeds = np.full(B, -1, dtype=np.int64)  # each env's layout (reset seed)
        self._steps = np.zeros(B, dtype=np.int64)
        self._obs = np.zeros((B, dim), dtype=np.float32)
        self._labels = np.zeros(B, dtype=np.int64)
        self._dead = np.zeros(B, dtype=bool)

    def _make(self, kwargs: dict) -> gym.Env:
        try:
            return gym.make(self.env_id, **kwargs)
        except (gym.error.Error, ModuleNotFoundError) as err:
            raise ValueError(f"cannot make {self.env_id}: {err}") from None

    # ----- what the env declares -----

    def _check_spaces(self) -> None:
        space = self._act_space
        if isinstance(space, gym.spaces.Discrete):
            self.action_kind = "discrete"
            self.n_actions = int(space.n)
        elif isinstance(space, gym.spaces.Box) and len(space.shape) == 1:
            self.action_kind = "box"
            self.n_actions = int(space.shape[0])
            self._box_low = space.low.astype(np.float64)
            self._box_high = space.high.astype(np.float64)
            self._box_finite = np.isfinite(self._box_low) & np.isfinite(self._box_high)
        else:
            raise ValueError(
                f"{self.env_id}: unsupported action space {space}; fdo trains Discrete actions "
                f"(DQN options) and Box vectors (PPO options) ({DOCS})"
            )
        try:
            flat = gym.spaces.flatten_space(self._obs_space)
        except (NotImplementedError, TypeError, ValueError) as err:
            flat = err
        if not isinstance(flat, gym.spaces.Box) or len(flat.shape) != 1:
            raise ValueError(
                f"{self.env_id}: unsupported observation space {self._obs_space}; fdo reads "
                f"observations Gymnasium can flatten into a vector (Box, Discrete, MultiBinary, "
                f"MultiDiscrete, Tuple or Dict of them) ({DOCS})"
            )
        low, high = flat.low.astype(np.float32), flat.high.astype(np.float32)
        self._flat_space = gym.spaces.Box(low, high, flat.shape, dtype=np.float32)
        self.observation_shape = (int(flat.shape[0]),)

    def _label_sets(self, given) -> tuple[frozenset[str], ...] | None:
        if given is None:
            return None
        try:
            sets = tuple(frozenset(s) for s in given if not isinstance(s, str))
        except TypeError:
            sets = ()
        if not sets or len(sets) != len(tuple(given)):
            raise ValueError(
                f"{self.env_id}: label_sets must be a sequence of sets of proposition names "
                f"(the sets that can hold together), not {_short(given)}"
            )
        unknown = sorted(set().union(*sets) - set(self.propositions))
        if unknown:
            raise ValueError(f"{self.env_id}: label_sets names {', '.join(unknown)}, not among "
                             f"its propositions ({', '.join(self.propositions)})")  # fmt: skip
        if self.single_label and any(len(s) > 1 for s in sets):
            raise ValueError(
                f"{self.env_id}: label_sets has sets of several propositions but single_label "
                "is True: set single_label = False on the env"
            )
        return sets

    def _propositions(self, env: gym.Env, given) -> tuple[str, ...]:
        from fdo.logic import Literal

        names = given if given is not None else getattr(env.unwrapped, "propositions", None)
        if names is None:
            raise ValueError(
                f"{self.env_id} declares no propositions: give its env a `propositions` "
                f"attribute (a sequence of names such as ('a', 'b', 'c')) or pass propositions=... "
                f"({DOCS})"
            )
        if isinstance(names, str) or not isinstance(names, Sequence) or not names:
            raise ValueError(
                f"{self.env_id}: propositions must be a non-empty sequence of names, not "
                f"{names!r} ({DOCS})"
            )
        names = tuple(names)
        for name in names:
            try:
                Literal(name)
            except (TypeError, ValueError) as err:
                raise ValueError(f"{self.env_id}: {err}") from None
        if len(set(names)) < len(names):
            raise ValueError(f"{self.env_id}: propositions {names} repeat a name")
        if len(names) > MAX_PROPOSITIONS:
            raise ValueError(f"{self.env_id}: {len(names)} propositions, at most "
                             f"{MAX_PROPOSITIONS} (one bit each of a label mask)")  # fmt: skip
        return names

    @property
    def observation_space(self) -> gym.spaces.Box:
        """One env's observation as fdo reads it: the flattened float32 vector."""
        return self._flat_space

    @property
    def action_space(self) -> gym.Space:
        return self._act_space

    # ----- layouts: an episode is fixed by its reset seed -----

    def get_layout(self, b: int) -> int:
        """The seed env ``b`` was last reset with (resetting with it replays the episode)."""
        seed = int(self._seeds[b])
        if seed < 0:
            raise RuntimeError("call reset() first")
        return seed

    def _check_layout(self, layout) -> None:
        if isinstance(layout, bool) or not isinstance(layout, (int, np.integer)) or layout < 0:
            raise ValueError(f"a layout of {self.env_id} is a reset seed (an int >= 0), got "
                             f"{layout!r}")  # fmt: skip

    # ----- the batched API -----

    def reset(self, seed: int | None = None, layouts: Sequence[int] | None = None) -> np.ndarray:
        """New episodes in every env, their seeds drawn from ``seed``, or on ``layouts`` (one
        reset seed per env; `reset_where` then resets with them again). The observations."""
        self._fixed = fixed_layouts(self, seed, layouts, self._check_layout)
        return self.reset_where(np.ones(self.num_envs, dtype=bool))

    def reset_where(self, mask: np.ndarray) -> np.ndarray:
        """New episodes in the envs of ``mask``; the observations of all envs."""
        idx = np.flatnonzero(reset_mask(mask, self.num_envs))
        if self._fixed is None:
            seeds = self.rng.integers(0, 2**31 - 1, size=len(idx))
        else:
            seeds = [self._fixed[b] for b in idx]
        for b, seed in zip(idx.tolist(), seeds):
            self._reset_env(b, int(seed))
        return self.observe()

    def _reset_env(self, b: int, seed: int) -> None:
        obs, info = self.envs[b].reset(seed=seed)
        self._seeds[b], self._steps[b], self._dead[b] = seed, 0, False
        self._obs[b] = self._flatten(obs, "reset")
        self._labels[b] = self._mask(info, "reset")

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Act in every env: (observations (B, dim) float32, label masks (B,) int64). An env that
        has terminated or truncated is not stepped: it keeps its observation, label 0, and
        `failed` is True for it until it is reset."""
        if self._seeds[0] < 0:
            raise RuntimeError("call reset() before step()")
        actions = np.asarray(actions)
        if len(actions) != self.num_envs:
            raise ValueError(f"got {len(actions)} actions for {self.num_envs} envs")
        for b, env in enumerate(self.envs):
            if self._dead[b]:
                self._labels[b] = 0
                continue
            obs, _, terminated, truncated, info = env.step(self._action(actions[b]))
            self._steps[b] += 1
            self._obs[b] = self._flatten(obs, "step")
            self._labels[b] = self._mask(info, "step")
            self._dead[b] = bool(terminated or truncated)
        return self.observe(), self._labels.copy()

    def _action(self, a):
        space = self._act_space
        if isinstance(space, gym.spaces.Discrete):
            return int(a) + int(space.start)
        # fdo's continuous actions lie in [-1, 1] per dimension: onto the Box's bounds
        a = np.asarray(a, dtype=np.float64)
        low, high = self._box_low, self._box_high
        return np.where(self._box_finite, low + (a + 1.0) * 0.5 * (high - low), a).astype(
            space.dtype
        )

    def failed(self) -> np.ndarray:
        """``(num_envs,)`` bool: the envs whose wrapped env terminated or truncated on its own
        before the episode limit (and has not been reset since; at the limit, its time limit is
        fdo's own). The task layer ends their episodes as failures."""
        return self._dead & (self._steps < self.max_episode_steps)

    def observe(self) -> np.ndarray:
        return self._obs.copy()

    def labels(self) -> np.ndarray:
        return self._labels.copy()

    def symbols(self, b: int = 0) -> frozenset[str]:
        """The propositions that hold in env ``b`` now."""
        return symbols_of(self._labels[b], self.propositions)

    # ----- checks of what the env returns -----

    def _flatten(self, obs, when: str) -> np.ndarray:
        space = self._obs_space
        if isinstance(space, gym.spaces.Box):  # any float dtype of the right shape and bounds
            x = np.asarray(obs)
            ok = (
                x.shape == space.shape
                and np.issubdtype(x.dtype, np.number)
                and bool(np.all(x >= space.low) & np.all(x <= space.high))
            )
        else:
            ok = space.contains(obs)
        if not ok:
            raise ValueError(
                f"{self.env_id}: {when}() returned an observation outside its observation space "
                f"{space}: {_short(obs)}"
            )
        return np.asarray(gym.spaces.flatten(space, obs), dtype=np.float32).reshape(-1)

    def _mask(self, info: dict, when: str) -> int:
        names = info.get("propositions") if isinstance(info, dict) else None
        if names is None:
            raise ValueError(
                f"{self.env_id}: {when}() gave no info['propositions']; fdo reads the "
                f"propositions true in the state entered there, a set of names (empty: none) "
                f"out of {', '.join(self.propositions)} ({DOCS})"
            )
        if isinstance(names, str) or not isinstance(names, (set, frozenset, list, tuple)):
            raise ValueError(
                f"{self.env_id}: {when}() gave info['propositions'] = {_short(names)}; it must "
                f"be a set or list of names (empty: none)"
            )
        mask = 0
        for name in names:
            try:
                mask |= 1 << self.propositions.index(name)
            except ValueError:
                raise ValueError(
                    f"{self.env_id}: {when}() gave info['propositions'] with {_short(name)}, "
                    f"not one of its declared propositions ({', '.join(self.propositions)})"
                ) from None
        if self.single_label and mask & (mask - 1):
            raise ValueError(
                f"{self.env_id}: {when}() gave info['propositions'] = {_short(names)}, several "
                f"at once; a world whose steps hold several propositions sets "
                f"single_label = False on its env ({DOCS})"
            )
        return mask

    # ----- pictures -----

    def render_rgb(self, b: int = 0) -> np.ndarray:
        """Env ``b``'s own picture if it renders ``rgb_array`` (register it with
        ``kwargs={"render_mode": "rgb_array"}``), else a plain grey placeholder (with a dark
        band while a proposition holds), so that GIFs still have one frame per step."""
        env = self.envs[b]
        if env.render_mode == "rgb_array":
            frame = np.asarray(env.render())
            if frame.ndim == 3 and frame.shape[2] in (3, 4):
                return frame[..., :3].astype(np.uint8)
        n = PLACEHOLDER_SIZE
        picture = np.full((n, n, 3), 200, dtype=np.uint8)
        if self._labels[b]:
            picture[n // 2 - 4 : n // 2 + 4] = 60
        return picture

    def render_ansi(self, b: int = 0) -> str:
        """Env ``b`` as text: its own ``ansi`` render if it has one, else its layout seed, step,
        the propositions that hold and the observation."""
        env = self.envs[b]
        if env.render_mode == "ansi":
            text = env.render()
            if isinstance(text, str):
                return text
        held = ", ".join(sorted(self.symbols(b))) or "none"
        return (
            f"{self.env_id} (layout seed {int(self._seeds[b])}), step {int(self._steps[b])}; "
            f"true: {held}; observation {_short(self._obs[b])}"
        )

    # ----- checkpoints -----

    def state_dict(self) -> dict:
        """The generator of new seeds, each env's layout seed and steps: what re-creates the
        batch. A user env cannot be saved mid-episode, so `load_state_dict` starts each env's
        episode again from its seed (``restarts_episodes``)."""
        return {
            "env": self.env_id,
            "rng": self.rng.bit_generator.state,
            "seeds": self._seeds.tolist(),
            "steps": self._steps.tolist(),
            "fixed": None if self._fixed is None else [int(s) for s in self._fixed],
        }

    def load_state_dict(self, state: dict) -> None:
        seeds = [int(s) for s in state["seeds"]]
        if len(seeds) != self.num_envs:
            raise ValueError(f"a state of {len(seeds)} envs for a batch of {self.num_envs}")
        self.rng.bit_generator.state = state["rng"]
        fixed = state.get("fixed")
        self._fixed = None if fixed is None else [int(s) for s in fixed]
        for b, seed in enumerate(seeds):
            if seed >= 0:
                self._reset_env(b, seed)

    def close(self) -> None:
        for env in self.envs:
            env.close()


def user_env_id(name: str) -> str | None:
    """``name`` if fdo builds it as a `GymBatch`: Gymnasium's ``"module:Id"`` (the module is
    imported now and must register ``Id``; ValueError if not) or a registered Gymnasium id that
    is no fdo world; None for any other name. The id is kept as given, so that a later process
    (``fdo eval`` on the agent) imports the module again."""
    if not isinstance(name, str) or not name:
        return None
    if ":" in name:
        module, _, gym_id = name.partition(":")
        try:
            importlib.import_module(module)
        except ImportError as err:
            raise ValueError(
                f"cannot import {module!r}, the module of the world {name!r} ({err}); is its "
                f"folder on the Python path (PYTHONPATH=folder)? ({DOCS})"
            ) from None
        if gym_id not in gym.registry:
            raise ValueError(
                f"importing {module!r} registered no Gymnasium env {gym_id!r}: call "
                f"gymnasium.register(id={gym_id!r}, entry_point=..., max_episode_steps=...) "
                f"when the module is imported ({DOCS})"
            )
        return name
    return name if name in gym.registry else None


@dataclass(frozen=True)
class GymEnvInfo:
    """What a config needs to know of your own env before a batch of it is built."""

    action_kind: str
    observation_shape: tuple[int, ...]
    propositions: tuple[str, ...]
    max_episode_steps: int
    single_label: bool = True


@lru_cache(maxsize=64)
def describe_gym_env(env_id: str) -> GymEnvInfo:
    """One env of ``env_id`` built and checked (`GymBatch`'s ValueErrors), then closed."""
    world = GymBatch(env_id, 1)
    try:
        return GymEnvInfo(
            world.action_kind, world.observation_shape, world.propositions,
            world.max_episode_steps, world.single_label,
        )  # fmt: skip
    finally:
        world.close()


def _short(value, limit: int = 120) -> str:
    text = (
        np.array2string(value, precision=3, threshold=32, max_line_width=10**6)
        if isinstance(value, np.ndarray)
        else repr(value)
    )
    return text if len(text) <= limit else text[: limit - 1] + "…"


__all__ = ["GymBatch", "GymEnvInfo", "describe_gym_env", "user_env_id"]
