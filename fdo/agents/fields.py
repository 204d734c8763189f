"""What the config sections share: ``isinstance`` for the annotations they use (which Python's
own cannot check), the checks of values several sections hold, and what the ``env`` field's
world says (its episode limit, whether PPO trains it, whether your own env can be trained)."""

from __future__ import annotations

import math
import types
import typing


def has_type(value, tp) -> bool:
    """``isinstance`` for the annotations TrainConfig uses (bool is no int; floats finite)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is typing.Literal:
        return value in args
    if origin in (typing.Union, types.UnionType):
        return any(has_type(value, a) for a in args)
    if origin is tuple:
        if not isinstance(value, tuple):
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(has_type(v, args[0]) for v in value)
        return len(value) == len(args) and all(has_type(v, a) for v, a in zip(value, args))
    if tp is type(None):
        return value is None
    if tp is bool:
        return isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if tp is float:
        return (
            isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        )
    return isinstance(value, tp)


MAX_WIDTH, MAX_LAYERS = 8192, 16
"""The widest and deepest MLP (``hidden``, ``perception_hidden``)."""


def one_of(allowed: tuple[str, ...]) -> str:
    return "one of " + ", ".join(repr(a) for a in allowed)


def widths_check(widths: tuple[int, ...]) -> tuple[bool, str]:
    """The test and requirement of an MLP's hidden widths."""
    ok = 1 <= len(widths) <= MAX_LAYERS and all(1 <= h <= MAX_WIDTH for h in widths)
    return ok, f"1 to {MAX_LAYERS} widths, each in 1..{MAX_WIDTH}"


# ----------------------------------------------------------------- the env field's world


def check_user_world(env, goal_planes: int) -> None:
    """Your own Gymnasium env (``module:Id``; docs/envs.md, "Your own world") is built once
    here to check it: its errors name what it lacks. DQN options (Discrete actions) or PPO
    options (Box actions) train it, on vector observations, so without goal planes (image
    channels or lidar rings)."""
    from fdo.envs.gym_adapter import describe_gym_env
    from fdo.envs.registry import is_user_env, resolve_env_id

    if not isinstance(env, str) or not env:
        return  # the checks of __post_init__ name it
    try:
        if not is_user_env(env):
            return
    except ValueError:
        return  # no world at all: named where it is built (fdo train names it first)
    info = describe_gym_env(resolve_env_id(env))
    if goal_planes:
        raise ValueError(
            f"invalid training config: goal_planes={goal_planes}: {env}'s "
            f"observations are vectors ({info.observation_shape[0]} floats, read by an MLP), "
            "which have no image channels to draw subgoals on: goal_planes must be 0"
        )


def episode_limit(env) -> int | None:
    """The registered episode limit of the world ``env``, None if it is no known world."""
    from fdo.envs.registry import ENV_SPECS, ROBOT_SPECS, resolve_env_id

    try:
        env_id = resolve_env_id(env)
    except (TypeError, ValueError, AttributeError):
        return None
    spec = ENV_SPECS.get(env_id) or ROBOT_SPECS.get(env_id)
    if spec is None:  # your own Gymnasium env: its registered limit
        from fdo.envs.gym_adapter import describe_gym_env

        try:
            return describe_gym_env(env_id).max_episode_steps
        except ValueError:
            return None  # what it lacks is named by check_user_world
    return spec.max_episode_steps if spec else None


def trains_on_policy(env) -> bool:
    """Whether the world ``env`` has Box actions (its class's ``action_kind``), so PPO trains
    it; False for a world that is not registered (the config's checks name it)."""
    from fdo.envs.registry import action_kind

    try:
        return isinstance(env, str) and action_kind(env) == "box"
    except ValueError:
        return False


__all__ = [
    "MAX_LAYERS",
    "MAX_WIDTH",
    "check_user_world",
    "episode_limit",
    "has_type",
    "one_of",
    "trains_on_policy",
    "widths_check",
]
