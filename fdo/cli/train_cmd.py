"""``fdo train``: Algorithm 1 with progress bar, logs, zero-shot learning curves, checkpoints."""

from __future__ import annotations

import inspect
import json
from pathlib import Path

import typer

from fdo.agents.config import TRAIN_PRESETS, TrainConfig, preset
from fdo.cli.config_options import config_parameters, overrides


def _load_config_file(path: Path) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise typer.BadParameter(f"cannot read config file {path}: {err}") from None
    if not isinstance(data, dict):
        raise typer.BadParameter(f"config file {path} holds no JSON object of config fields")
    return data


def _train(
    env: str | None,
    config_file: Path | None,
    out: Path | None,
    resume: bool,
    quiet: bool,
    no_her: bool,
    no_value: bool,
    **fields,
) -> None:
    from fdo.evaluate.training import train

    values = overrides(TrainConfig, fields)
    if no_her:
        values["use_her"] = False
    if no_value:
        values["use_value"] = False
    try:
        if config_file is not None:  # a run's config.json, then the options given here
            base = _load_config_file(config_file)
            config = TrainConfig.from_dict({**base, **values, **({"env": env} if env else {})})
        elif (env or "letter") in TRAIN_PRESETS:
            config = preset(env or "letter", **values)
        else:
            config = TrainConfig(env=env, **values)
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
            annotation=str | None,
            default=typer.Option(
                None, help=f"preset ({', '.join(TRAIN_PRESETS)}) or env id (default: letter)"
            ),
        ),
        inspect.Parameter(
            "config_file",
            inspect.Parameter.KEYWORD_ONLY,
            annotation=Path | None,
            default=typer.Option(
                None,
                "--config",
                help="start from a run's config.json (every field), then the options given",
            ),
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
