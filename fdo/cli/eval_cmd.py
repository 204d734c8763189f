"""``fdo eval``: zero-shot evaluation of a checkpoint on unseen tasks and fresh layouts."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from fdo.cli.planner_options import (
    kappa_option,
    planner_settings,
    score_option,
    symmetric_option,
)


def eval(
    checkpoint: Path = typer.Option(..., help="agent.pt or checkpoint.pt"),
    tasks: str = typer.Option(
        "dnf",
        help="'dnf' or 'recursive' (A.3), 'long:D' (A.6: 3 terms of D distinct letters, "
        'e.g. long:6), or a formula such as "a ; (b | c)"',
    ),
    episodes: int = typer.Option(100, min=1, help="episodes (each a fresh layout)"),
    seed: int = typer.Option(0, help="evaluation seed: fixes every layout and task"),
    env: str | None = typer.Option(None, help="world to evaluate in (default: the one trained on)"),
    json_out: Path | None = typer.Option(
        None, "--json", help="write every episode as a JSON record"
    ),
    kappa: float | None = kappa_option(),
    score: str = score_option(),
    symmetric: bool = symmetric_option(),
) -> None:
    """Evaluate with the MPC option planner; print success, return, steps and optimality."""
    from fdo.agents import load_agent
    from fdo.envs import resolve_env_id
    from fdo.evaluate import evaluate, summarize
    from fdo.logic import FormulaError

    try:
        agent = load_agent(checkpoint)
        env_id = resolve_env_id(env or agent.config.env)
        planner = planner_settings(score, symmetric)
        records = evaluate(agent, env_id, tasks, episodes, seed, kappa=kappa, planner=planner)
    except FormulaError as err:
        typer.echo(f"error: bad task formula: {err}", err=True)
        raise typer.Exit(2) from None
    except (FileNotFoundError, ValueError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    s = summarize(records)
    table = Table(
        title=f"{agent.config.method} on {env_id}: {tasks} ({episodes} episodes, seed {seed})"
    )
    for col in ("metric", "mean", "95% CI"):
        table.add_column(col)
    for name, (mean, ci) in [
        ("success", s.success),
        ("return", s.episode_return),
        ("steps", s.steps),
        ("optimality", s.optimality),
    ]:
        table.add_row(name, f"{mean:.3f}", f"±{ci:.3f}")
    Console().print(table)
    if json_out:
        json_out.parent.mkdir(parents=True, exist_ok=True)
        json_out.write_text(json.dumps([r.to_json() for r in records], indent=1) + "\n")
        typer.echo(f"wrote {len(records)} episodes to {json_out}")
