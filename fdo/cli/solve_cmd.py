"""``fdo solve``: one episode of one task, drawn, with the planner's choice at every re-plan."""

from __future__ import annotations

from pathlib import Path

import typer

from fdo.cli.planner_options import (
    kappa_option,
    planner_settings,
    score_option,
    symmetric_option,
)


def solve(
    checkpoint: Path = typer.Option(..., help="agent.pt or checkpoint.pt"),
    task: str = typer.Option(..., help='formula, e.g. "a ; (b | c)"'),
    seed: int = typer.Option(0, help="layout seed"),
    env: str | None = typer.Option(None, help="world (default: the one trained on)"),
    gif: Path | None = typer.Option(None, help="write the episode as an animated GIF"),
    kappa: float | None = kappa_option(),
    score: str = score_option(),
    symmetric: bool = symmetric_option(),
) -> None:
    """Solve one task zero-shot and show how (subgoal sequence chosen at each re-plan)."""
    import imageio.v2 as imageio

    from fdo.agents import load_agent
    from fdo.envs import make_batch, resolve_env_id
    from fdo.evaluate.zero_shot import (
        draw_episode,
        make_policy,
        propositions_of,
        run_episodes,
        task_sampler,
    )
    from fdo.logic import FormulaError

    try:
        agent = load_agent(checkpoint)
        env_id = resolve_env_id(env or agent.config.env)
        layout, formula, optimum = draw_episode(
            env_id, seed, task_sampler(task, propositions_of(agent))
        )
        policy = make_policy(agent, kappa=kappa, **planner_settings(score, symmetric))
    except FormulaError as err:
        typer.echo(f"error: bad task formula: {err}", err=True)
        raise typer.Exit(2) from None
    except (FileNotFoundError, ValueError, RuntimeError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    world = make_batch(env_id, 1)
    world.reset(layouts=[layout])
    typer.echo(world.render_ansi(0))
    frames: list = []
    steps, success, history = run_episodes(
        agent, env_id, [layout], [formula], planner=policy, frames=frames, seeds=[seed]
    )
    for plan in history[0]:
        seq = " -> ".join(str(lit) for lit in plan.sequence)
        typer.echo(f"step {plan.step:3d}  task {plan.formula}  plan {seq}  V={plan.value:.3f}")
    verdict = "solved" if success[0] else "FAILED"
    typer.echo(f"{verdict} in {int(steps[0])} steps (optimum {optimum})")
    if gif:
        gif.parent.mkdir(parents=True, exist_ok=True)
        imageio.mimsave(gif, frames, duration=0.25, loop=0)
        typer.echo(f"wrote {gif}")
