"""``fdo train``: Algorithm 1 with progress bar, logs, zero-shot learning curves, checkpoints."""

from __future__ import annotations

import inspect
import json
import math
from pathlib import Path

import typer

from fdo.agents.config import DQNConfig, PPOConfig, TrainConfig
from fdo.agents.presets import TRAIN_PRESETS, is_user_preset, preset, user_preset
from fdo.cli.common import check_writable, device_option, fail, fail_write, resolve_device_option
from fdo.cli.config_options import config_parameters, overrides

CONFIG_CLASSES = (TrainConfig, DQNConfig, PPOConfig)
"""Where ``fdo train``'s options come from: the shared fields, then each learner's section."""


def _load_config_file(path: Path) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        fail(f"cannot read config file {path}: {err}")
    if not isinstance(data, dict):
        fail(f"config file {path} holds no JSON object of config fields")
    return data


def conflicts(given: dict, base: dict, no_her: bool, no_value: bool) -> list[str]:
    """Options given together that contradict each other, or that the method would ignore.
    ``given``: the config fields given as options; ``base``: the fields they apply to (a run's
    config file or the preset). A flag set against the method itself (``--method gcn-ltl
    --encoder gru``) is refused by ``TrainConfig``."""
    out = []
    if no_value and given.get("use_value") is True:
        out.append("--no-value and --use-value contradict each other")
    if no_her and given.get("use_her") is True:
        out.append("--no-her and --use-her contradict each other")
    method = given.get("method", base.get("method", "fdo"))
    try:
        kind = TrainConfig(method=method)  # what the method is: its properties
    except ValueError:
        return out  # an unknown method: building the config says so
    if kind.is_formula:
        if given.get("q_return_bound") is True:
            out.append(f"--method {method} has no option critics to bound: drop --q-return-bound")
        if given.get("goal_planes"):
            out.append(f"--method {method} has no option critics to draw --goal-planes for")
    value_off = (
        not kind.has_value or no_value or given.get("use_value", base.get("use_value")) is False
    )
    floor_given = "v_q_floor" in given or no_value or "use_value" in given or "method" in given
    if value_off and given.get("v_q_floor", base.get("v_q_floor")) is True and floor_given:
        out.append("--v-q-floor raises the targets of V, and this run has no V")
    her_off = kind.is_formula or no_her or given.get("use_her") is False
    if her_off and "her_ratio" in given:
        out.append("--her-ratio sets how many failed episodes HER relabels, and HER is off")
    return out


def _train(
    env: str | None,
    config_file: Path | None,
    out: Path | None,
    resume: bool,
    quiet: bool,
    no_her: bool,
    no_value: bool,
    device: str,
    **fields,
) -> None:
    from fdo.agents import TrainingError
    from fdo.agents.checkpoint import CheckpointWriteError
    from fdo.agents.run import train
    from fdo.evaluate.during_training import evaluate_trainer

    try:
        values = overrides(CONFIG_CLASSES, fields)
    except ValueError as err:
        fail(str(err))
    torch_device = resolve_device_option(device)  # a run option: not in the config
    if config_file is not None:
        base = _load_config_file(config_file)
    else:  # a preset, or your own Gymnasium env (module:Id) with USER_ENV_PRESET
        try:
            base = dict(
                user_preset(env) if is_user_preset(env) else TRAIN_PRESETS.get(env or "letter", {})
            )
        except ValueError as err:  # your own env, built to ask its actions: what it lacks
            fail(str(err))
    clash = conflicts(values, base, no_her, no_value)
    if clash:
        fail("; ".join(clash))
    if no_her:
        values["use_her"] = False
    if no_value:
        values["use_value"] = False
    try:
        if config_file is not None:  # a run's config.json, then the options given here
            config = TrainConfig.from_dict({**base, **values, **({"env": env} if env else {})})
        elif (env or "letter") in TRAIN_PRESETS or is_user_preset(env):
            config = preset(env or "letter", **values)
        else:
            config = TrainConfig(env=env, **values)
    except (TypeError, ValueError) as err:
        fail(str(err))
    from fdo.envs import resolve_env_id

    try:  # before anything is written: a mistyped world leaves no run directory behind
        resolve_env_id(config.env)
    except ValueError as err:
        fail(str(err))
    name = config.env.replace("/", "_").replace(":", "_")  # module:Id of your own env too
    out = out or Path("runs") / f"{name}-{config.method}-s{config.seed}"
    check_writable(out, directory=True)
    if resume and not (Path(out) / "checkpoint.pt").exists():
        fail(f"nothing to resume in {out} (no checkpoint.pt there); drop --resume to start a run")
    where = "" if torch_device.type == "cpu" else f" on {torch_device}"
    typer.echo(
        f"training {config.method} on {config.env} for {config.total_steps:,} steps{where} -> {out}"
    )
    try:
        train(
            config,
            out,
            resume=resume,
            progress=not quiet,
            evaluator=evaluate_trainer,
            device=torch_device,
        )
    except (
        FileExistsError,
        FileNotFoundError,
        ValueError,
        TrainingError,
        CheckpointWriteError,
    ) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    except OSError as err:  # a full disk under the run's lock, logs or TensorBoard files
        fail_write(err, out)
    except KeyboardInterrupt:
        saved = Path(out) / "checkpoint.pt"
        where = f"saved {saved}; continue with --resume" if saved.exists() else "nothing saved"
        typer.echo(f"interrupted: {where}", err=True)
        raise typer.Exit(130) from None
    typer.echo(f"done: {out / 'agent.pt'}")
    for line in run_summary(out, config):
        typer.echo(line)


def run_summary(out: Path, config: TrainConfig) -> list[str]:
    """What a finished run tells: its last zero-shot evaluation per family (from
    ``OUT/evals.csv``), where its TensorBoard logs are, and how to plot its learning curves."""
    from fdo.viz.evals import exact_optimum, read_evals

    lines = []
    path = Path(out) / "evals.csv"
    try:
        evals = read_evals(path, lambda text: typer.echo(text, err=True)) if path.exists() else {}
    except ValueError as err:  # the run is done: say why there are no scores, and go on
        lines.append(f"no final scores: {err}")
        evals = None
    if evals:
        last = max(step for _, step in evals)
        ratio = "optimality" if exact_optimum(config.env) else "bound / steps"
        lines.append(
            f"final zero-shot scores at {last:,} env steps ({config.eval_episodes} episodes per "
            f"family, evaluation seed {config.eval_seed}; ± 95% CI):"
        )
        width = max(len(family) for family, _ in evals)
        for (family, step), row in evals.items():
            if step == last:
                cells = [
                    f"{label} {_with_ci(row, metric)}"
                    for metric, label in (("success", "success"), ("optimality", ratio))
                ]
                lines.append(f"  {family:<{width}}  " + "   ".join(cells))
    elif evals is not None:
        lines.append(f"no zero-shot evaluation was logged in {path}")
    if (Path(out) / "tb").is_dir():
        lines.append(f"training logs: tensorboard --logdir {Path(out) / 'tb'}")
    lines.append(f"learning curves: fdo plot {out}")
    return lines


def _with_ci(row: dict, metric: str) -> str:
    if metric not in row or math.isnan(row[metric]):  # nan: no optimum (your own env)
        return "–"
    ci = row.get(f"{metric}_ci")
    return f"{row[metric]:.2f}" + (f" ± {ci:.2f}" if ci is not None else "")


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
        inspect.Parameter(
            "device",
            inspect.Parameter.KEYWORD_ONLY,
            annotation=str,
            default=device_option(),
        ),
    ]
    train_command.__signature__ = inspect.Signature(
        base
        + config_parameters(
            CONFIG_CLASSES, {"env", "dqn", "ppo"}, minimum={"seed": 0, "eval_seed": 0}
        )
    )
    train_command.__doc__ = (
        "Train options (Algorithm 1) on a world preset; every config field is an option."
    )
    return train_command


train = _build()
