"""What the config sections share: ``isinstance`` for the annotations they use (which Python's
own cannot check), and the checks of values several sections hold."""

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


__all__ = ["MAX_LAYERS", "MAX_WIDTH", "has_type", "one_of", "widths_check"]
