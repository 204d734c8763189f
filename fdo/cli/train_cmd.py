"""``fdo train``: Algorithm 1 with progress bar, logs, zero-shot learning curves, checkpoints."""

from __future__ import annotations

import inspect
from pathlib import Path

import typer

from fdo.agents.config import PRESETS, TrainConfig, preset
from fdo.cli.config_options import config_parameters, overrides


def _train(
    env: str, out: Path | None, resume: bool, quiet: bool, no_her: bool, no_value: bool, **fields
) -> None:
    from fdo.evaluate.training import train

    name = env if env in PRESETS else None
    values = overrides(TrainConfig, fields)
    if no_her:
        values["use_her"] = False
    if no_value:
        values["use_value"] = False
    try:
        config = preset(name, **values) if name else TrainConfig(env=env, **values)
    except (TypeError, ValueError) as err:
        raise typer.BadParameter(str(err)) from None
    out = out or Path("runs") / f"{config.env.replace('/', '_')}-{config.method}-s{config.seed}"
    typer.echo(
        f"training {config.method} on {config.env} for {config.total_steps:,} steps -> {out}"
    )
    try:
        train(config, out, resume=resume, progress=not quiet)
    except (FileExistsError, ValueError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    typer.echo(f"done: {out / 'agent.pt'}")


def _build():
    def train_command(**kwargs):
        _train(**kwargs)

    base = [
        inspect.Parameter(
            "env",
            inspect.Parameter.KEYWORD_ONLY,
            annotation=str,
            default=typer.Option("letter", help=f"preset ({', '.join(PRESETS)}) or env id"),
        ),
        inspect.Parameter(
            "out",
            inspect.Parameter.KEYWORD_ONLY,
            annotation=Path | None,
            default=typer.Option(None, help="run directory (default runs/<env>-<method>-s<seed>)"),
        ),
        inspect.Parameter(
            "resume",
            inspect.Parameter.KEYWORD_ONLY,
            annotation=bool,
            default=typer.Option(False, help="continue from OUT/checkpoint.pt"),
        ),
        inspect.Parameter(
            "quiet",
            inspect.Parameter.KEYWORD_ONLY,
            annotation=bool,
            default=typer.Option(False, help="no progress bar"),
        ),
        inspect.Parameter(
            "no_her",
            inspect.Parameter.KEYWORD_ONLY,
            annotation=bool,
            default=typer.Option(False, "--no-her", help="ablation: no hindsight relabelling"),
        ),
        inspect.Parameter(
            "no_value",
            inspect.Parameter.KEYWORD_ONLY,
            annotation=bool,
            default=typer.Option(False, "--no-value", help="ablation: no multi-step value V"),
        ),
    ]
    train_command.__signature__ = inspect.Signature(base + config_parameters(TrainConfig, {"env"}))
    train_command.__doc__ = (
        "Train options (Algorithm 1) on a world preset; every config field is an option."
    )
    return train_command


train = _build()
