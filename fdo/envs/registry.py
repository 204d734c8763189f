"""Every environment id of the project, registered in this one place.

Episode limits: 75 steps on the 7x7 Letter worlds (as LTL2Action's letter world), ``15 * n``
on the long-horizon Letter worlds of Appendix A.6 (150, 225, 300), 100 on the 9x9 Room, 1000 on
the Navigation worlds (continuous: MuJoCo robots, Box actions), which live in `ROBOT_SPECS`
(`ENV_SPECS` holds the exact, discrete worlds); `resolve_env_id` and `make_batch` take both, and
your own registered Gymnasium env (``"module:Id"``, or any Gymnasium id that is no fdo world),
built as a `fdo.envs.gym_adapter.GymBatch` (docs/envs.md, "Your own world").
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from fdo.envs.flat.world import BatchedFlatWorld
from fdo.envs.grid.letter import BatchedLetterWorld
from fdo.envs.gym_adapter import GymBatch, describe_gym_env, user_env_id
from fdo.envs.protocol import BatchedWorld


@dataclass(frozen=True)
class EnvSpec:
    """How to build one registered world, batched (``world_cls``) or single (``entry_point``)."""

    world_cls: type[BatchedWorld]
    """Any class with the world protocol of ``fdo.envs.protocol``, built as
    ``world_cls(num_envs=..., max_episode_steps=..., **kwargs)``."""
    entry_point: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    max_episode_steps: int = 75


_LETTER = "fdo.envs.grid.letter:LetterEnv"

ENV_SPECS: dict[str, EnvSpec] = {
    "fdo/Letter-v0": EnvSpec(BatchedLetterWorld, _LETTER, dict(n=7, m=10), 75),
    "fdo/LetterWorld-v0": EnvSpec(
        BatchedLetterWorld, _LETTER, dict(n=7, m=24, k=12, balanced=True), 75
    ),
    "fdo/Letter10-v0": EnvSpec(
        BatchedLetterWorld, _LETTER, dict(n=10, m=16, k=8, balanced=True), 150
    ),
    "fdo/Letter15-v0": EnvSpec(
        BatchedLetterWorld, _LETTER, dict(n=15, m=16, k=8, balanced=True), 225
    ),
    "fdo/Letter20-v0": EnvSpec(
        BatchedLetterWorld, _LETTER, dict(n=20, m=16, k=8, balanced=True), 300
    ),
}

#: Short names accepted wherever an env id is.
ENV_ALIASES: dict[str, str] = {
    "letter": "fdo/Letter-v0",
    "letterworld": "fdo/LetterWorld-v0",
    "letter10": "fdo/Letter10-v0",
    "letter15": "fdo/Letter15-v0",
    "letter20": "fdo/Letter20-v0",
}


def _add_room() -> None:
    try:
        from fdo.envs.grid.room import BatchedRoomWorld
    except ImportError:
        return
    ENV_SPECS["fdo/Room-v0"] = EnvSpec(
        BatchedRoomWorld, "fdo.envs.grid.room:RoomEnv", dict(size=9, m=8), 100
    )
    ENV_ALIASES["room"] = "fdo/Room-v0"
    # The same world seen from the agent (centred canvas, off-map = wall), as Letter is seen.
    ENV_SPECS["fdo/RoomEgo-v0"] = EnvSpec(
        BatchedRoomWorld, "fdo.envs.grid.room:RoomEnv", dict(size=9, m=8, egocentric=True), 100
    )
    ENV_ALIASES["room-ego"] = "fdo/RoomEgo-v0"


_add_room()

#: The continuous worlds (`fdo.envs.nav`, docs/nav.md): `BatchedWorld` without `ExactWorld`.
ROBOT_SPECS: dict[str, EnvSpec] = {}


NAV_MISSING: dict[str, str] = {}
"""Without MuJoCo (the ``nav`` extra): each Navigation id and alias, and why it is missing."""


def _add_nav() -> None:
    try:
        from fdo.envs.nav import BatchedNavWorld
    except ImportError as err:
        BatchedNavWorld, missing = None, f"{type(err).__name__}: {err}"
    nav = "fdo.envs.nav:NavEnv"
    nav1 = dict(colours=("green", "yellow", "blue"))
    nav2 = dict(colours=("green", "yellow", "blue", "magenta", "cyan"))
    presets = {
        # The paper's Nav1 / Nav2 (A.5) on LTL2Action's ZoneEnv geometry (radius 0.25, walls).
        "fdo/Nav1-Point-v0": ("nav1-point", dict(robot="point", **nav1)),
        "fdo/Nav2-Point-v0": ("nav2-point", dict(robot="point", **nav2)),
        "fdo/Nav1-Car-v0": ("nav1-car", dict(robot="car", **nav1)),
        "fdo/Nav2-Car-v0": ("nav2-car", dict(robot="car", **nav2)),
        # LTL2Action's ZoneEnv: 2 zones each of 4 colours, radius 0.25, walls at ±2.5.
        "fdo/Zones-Point-v0": (
            "zones",
            dict(robot="point", colours=("jetblack", "red", "white", "yellow")),
        ),
        # DeepLTL's PointLtl2-v0: radius 0.4, lidar gain 0.5, invisible boundary at ±3.3.
        "fdo/PointLtl2-v0": (
            "pointltl2",
            dict(
                robot="point",
                colours=("green", "yellow", "blue", "magenta"),
                radius=0.4,
                lidar_gain=0.5,
                walls=None,
                boundary=3.3,
            ),
        ),
    }
    for env_id, (alias, kwargs) in presets.items():
        if BatchedNavWorld is None:
            NAV_MISSING[env_id.lower()] = NAV_MISSING[alias] = missing
            continue
        ROBOT_SPECS[env_id] = EnvSpec(BatchedNavWorld, nav, kwargs, 1000)
        ENV_ALIASES[alias] = env_id


_add_nav()

# DeepLTL's FlatWorld (docs/envs.md, "FlatWorld"): continuous positions, no exact optimum, so
# with the continuous worlds, though its actions are Discrete(9).
ROBOT_SPECS["fdo/FlatWorld-v0"] = EnvSpec(BatchedFlatWorld, "fdo.envs.flat:FlatEnv", {}, 500)
ENV_ALIASES["flatworld"] = "fdo/FlatWorld-v0"


def resolve_env_id(name_or_id: str) -> str:
    """``"letter"`` -> ``"fdo/Letter-v0"``; a registered id is returned as is."""
    if name_or_id in ENV_SPECS or name_or_id in ROBOT_SPECS:
        return name_or_id
    key = name_or_id.lower()
    if key in ENV_ALIASES:
        return ENV_ALIASES[key]
    if key in NAV_MISSING:
        raise ValueError(
            f"{name_or_id!r} is a Navigation world, which needs MuJoCo: pip install 'fdo[nav]' "
            f"(importing it failed: {NAV_MISSING[key]})"
        )
    user = user_env_id(name_or_id)  # your own Gymnasium env ("module:Id"): a GymBatch
    if user is not None:
        return user
    names = [*ENV_SPECS, *ROBOT_SPECS, *ENV_ALIASES]
    cased = {n.lower(): n for n in reversed(names)}  # a spelling's registered id or alias
    close = difflib.get_close_matches(key, list(cased), n=1, cutoff=0.6)
    hint = f"did you mean {cased[close[0]]!r}? " if close else ""
    known = ", ".join(names)
    raise ValueError(
        f"unknown environment {clip(name_or_id)!r}; {hint}known: {known}, or your own "
        "registered Gymnasium env as module:Id (docs/envs.md, 'Your own world')"
    )


def is_user_env(env: str) -> bool:
    """Whether ``env`` (an id or preset name) is a Gymnasium env of your own, built as a
    `GymBatch`, not a world of ``ENV_SPECS`` / ``ROBOT_SPECS``."""
    env_id = resolve_env_id(env)
    return env_id not in ENV_SPECS and env_id not in ROBOT_SPECS


def action_kind(env: str) -> str:
    """``"discrete"`` or ``"box"``: the actions of the world ``env`` (an id or preset name), as its
    class declares them (``action_kind``), which decide the learner that trains in it. A
    Navigation world is ``"box"`` also where MuJoCo is missing (building it then fails)."""
    try:
        env_id = resolve_env_id(env)
    except ValueError:
        if isinstance(env, str) and env.lower() in NAV_MISSING:
            return "box"
        raise
    if env_id not in ENV_SPECS and env_id not in ROBOT_SPECS:
        return describe_gym_env(env_id).action_kind  # built once to ask its action space
    spec = ENV_SPECS[env_id] if env_id in ENV_SPECS else ROBOT_SPECS[env_id]
    return spec.world_cls.action_kind


def single_label(env: str) -> bool:
    """Whether a step of the world ``env`` (an id or preset name) holds at most one proposition
    (its class's or env's ``single_label``, True if it says nothing): tasks in it are parsed
    with ``single_event`` set to it (`fdo.logic.parse_task`)."""
    env_id = resolve_env_id(env)
    if env_id not in ENV_SPECS and env_id not in ROBOT_SPECS:
        return describe_gym_env(env_id).single_label
    spec = ENV_SPECS[env_id] if env_id in ENV_SPECS else ROBOT_SPECS[env_id]
    return bool(getattr(spec.world_cls, "single_label", True))


def clip(text: str, limit: int = 80) -> str:
    """``text`` cut to ``limit`` characters with an ellipsis: what a message echoes of input."""
    text = str(text)
    return text if len(text) <= limit else text[: limit - 1] + "…"


MAX_BATCH = 65_536
"""The most worlds ``make_batch`` builds at once (a Navigation world holds about 18 kB of
MuJoCo state, so 10**6 of them would take 18 GB)."""


def make_batch(env_id: str, num_envs: int, **overrides: Any) -> BatchedWorld:
    """A batch of ``num_envs`` worlds of ``env_id`` (or preset name); ``overrides`` replace the
    registered constructor arguments (including ``max_episode_steps``). Call ``reset`` next."""
    env_id = resolve_env_id(env_id)
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
        raise ValueError(f"num_envs must be an integer, got {num_envs!r}")
    if num_envs < 1:
        raise ValueError(f"num_envs must be at least 1, got {num_envs}")
    if num_envs > MAX_BATCH:
        raise ValueError(
            f"num_envs={num_envs}: a batch holds 1 to {MAX_BATCH:,} worlds (a Navigation world "
            f"takes about 18 kB, so {num_envs:,} would need about {num_envs * 18e3 / 1e9:.1f} GB)"
        )
    num_envs = int(num_envs)
    if env_id not in ENV_SPECS and env_id not in ROBOT_SPECS:  # your own Gymnasium env
        return GymBatch(env_id, num_envs, **overrides)
    spec = ENV_SPECS[env_id] if env_id in ENV_SPECS else ROBOT_SPECS[env_id]
    kwargs = {**spec.kwargs, "max_episode_steps": spec.max_episode_steps, **overrides}
    if "propositions" in overrides and "k" not in overrides:
        kwargs.pop("k", None)  # custom names fix the number of letters
    return spec.world_cls(num_envs=num_envs, **kwargs)


def register_envs() -> None:
    """Register every id with Gymnasium (idempotent)."""
    for env_id, spec in {**ENV_SPECS, **ROBOT_SPECS}.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=spec.entry_point,
                kwargs={**spec.kwargs, "max_episode_steps": spec.max_episode_steps},
                max_episode_steps=spec.max_episode_steps,
            )
