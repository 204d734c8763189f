"""The MPC planner's options, one per ``PlannerConfig`` field with the field's docstring as its
help, shared by ``fdo eval``, ``fdo solve`` and ``fdo demo`` so that a replayed episode runs the
planner the evaluation ran.

Every option defaults to None, "not given": a flag the user gives wins, a flag not given falls
back to the setting stored with the agent (``agent.planner``), then to ``PlannerConfig()``.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import typing

import typer

from fdo.cli.config_options import field_docs
from fdo.planner import SCORES, PlannerConfig

#: The option of a field whose plain name a command uses for something else.
FLAG_NAMES = {"seed": "planner_seed"}


def _parameters() -> list[inspect.Parameter]:
    docs = field_docs(PlannerConfig)
    hints = typing.get_type_hints(PlannerConfig)
    params = []
    for f in dataclasses.fields(PlannerConfig):
        tp = hints[f.name]
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if typing.get_origin(tp) is typing.Literal:
            tp, extra = str, f" ({' | '.join(SCORES)})"
        elif args:  # X | None
            tp, extra = args[0], ""
        else:
            extra = ""
        name = FLAG_NAMES.get(f.name, f.name)
        default = getattr(PlannerConfig(), f.name)
        shown = "fitted to the critic" if f.name == "kappa" else default
        params.append(
            inspect.Parameter(
                name,
                inspect.Parameter.KEYWORD_ONLY,
                annotation=typing.Optional[tp],  # noqa: UP045 (tp is a runtime value)
                default=typer.Option(
                    None,
                    help=f"{docs.get(f.name, '')}{extra}",
                    rich_help_panel="Planner",
                    show_default=f"the agent's stored setting, else {shown}",
                ),
            )
        )
    return params


def with_planner_options(command):
    """Give a typer command one option per ``PlannerConfig`` field; it receives them as one
    keyword, ``planner``: the dict of the fields the user gave (those not given are left out)."""
    own = [p for p in inspect.signature(command).parameters.values() if p.name != "planner"]
    names = {FLAG_NAMES.get(f.name, f.name): f.name for f in dataclasses.fields(PlannerConfig)}

    @functools.wraps(command)
    def wrapper(**kwargs):
        given = {
            field: kwargs.pop(flag) for flag, field in names.items() if kwargs.get(flag) is not None
        }
        for flag in names:
            kwargs.pop(flag, None)
        return command(planner=given, **kwargs)

    wrapper.__signature__ = inspect.Signature(own + _parameters())
    return wrapper


def resolve_planner(agent, given: dict) -> PlannerConfig:
    """The settings a command runs with: the flags ``given``, then the agent's stored
    settings, then the defaults (``PlannerConfig.for_agent``); ``ValueError`` if bad."""
    return PlannerConfig.for_agent(agent, **given)


def describe_planner(agent, config: PlannerConfig) -> str:
    """How the agent executes tasks, one line for the terminal."""
    from fdo.agents import FormulaAgent

    if isinstance(agent, FormulaAgent):
        return f"none ({agent.config.method} acts greedily on Q(s, a; task))"
    if agent.config.is_formula:  # a continuous world's formula baseline (PPO)
        how = "samples" if config.stochastic else "the mean"
        return f"none ({agent.config.method} acts with {how} of its Gaussian pi(a | s; task))"
    return config.describe()
