"""``fdo solve``: one episode of one task, drawn, with the planner's choice at every re-plan; or
one episode of an ``fdo eval --json`` file run again with the settings it ran with."""

from __future__ import annotations

from pathlib import Path

import typer

from fdo.cli.common import (
    check_writable,
    device_option,
    fail,
    resolve_device_option,
    write_output,
)
from fdo.cli.planner_options import describe_planner, with_planner_options


def _replayed(replay: Path, index: int) -> tuple[dict, dict]:
    """(settings, record) of episode ``index`` of an eval file; settings are {} in old files."""
    from fdo.evaluate.zero_shot import load_records

    try:
        settings, records = load_records(replay)
    except (OSError, ValueError) as err:
        fail(f"cannot replay {replay}: {getattr(err, 'strerror', None) or err}")
    if not records:
        fail(f"cannot replay {replay}: it holds no episodes")
    if index >= len(records):
        fail(f"--record {index}: {replay} holds episodes 0 to {len(records) - 1}")
    record = records[index]
    if not isinstance(record, dict) or not {"task", "seed"} <= set(record):
        fail(f"cannot replay {replay}: episode {index} has no task and seed")
    return settings or {}, record


@with_planner_options
def solve(
    checkpoint: Path | None = typer.Option(
        None, help="agent.pt or checkpoint.pt (with --replay: default the file's)"
    ),
    task: str | None = typer.Option(
        None, help='formula, e.g. "a ; (b | c)" (with --replay: default the episode\'s)'
    ),
    seed: int | None = typer.Option(
        None, min=0, help="episode seed: fixes the layout (default 0; with --replay the episode's)"
    ),
    env: str | None = typer.Option(None, help="world (default: the one trained on)"),
    gif: Path | None = typer.Option(None, help="write the episode as an animated GIF"),
    replay: Path | None = typer.Option(
        None,
        help="an fdo eval --json file: run one of its episodes again with the checkpoint, world "
        "and planner settings it ran with (flags given here win)",
    ),
    record: int = typer.Option(0, min=0, help="with --replay: which episode (0 = the first)"),
    device: str = device_option(),
    planner: dict | None = None,
) -> None:
    """Solve one task zero-shot and show how (subgoal sequence chosen at each re-plan)."""
    import imageio.v2 as imageio

    from fdo.agents import load_agent
    from fdo.envs import ExactWorld, make_batch
    from fdo.envs.gym_adapter import GymBatch
    from fdo.evaluate.zero_shot import (
        UnsolvableTask,
        draw_episode,
        make_policy,
        propositions_of,
        resolve_world,
        run_episodes,
        task_sampler,
    )
    from fdo.logic import FormulaError, is_infinite
    from fdo.planner import PlannerConfig

    check_writable(gif)
    torch_device = resolve_device_option(device)
    settings, episode = _replayed(replay, record) if replay is not None else ({}, None)
    if checkpoint is None:
        if not settings.get("checkpoint"):
            where = f"{replay} records none" if replay is not None else "give --checkpoint PATH"
            fail(f"which agent? {where}")
        checkpoint = Path(settings["checkpoint"])
    if task is None:
        if episode is None:
            fail("give --task FORMULA, or --replay an fdo eval --json file")
        task = str(episode["task"])
    if seed is None:
        seed = int(episode["seed"]) if episode is not None else 0
    try:
        agent = load_agent(checkpoint, torch_device)
        env_id = resolve_world(agent, env or settings.get("env"), str(checkpoint))
        stored = PlannerConfig.for_agent(agent).to_dict()
        config = PlannerConfig.from_dict(
            {**stored, **(settings.get("planner") or {}), **(planner or {})}
        )
        layout, formula, optimum = draw_episode(
            env_id, seed, task_sampler(task, propositions_of(agent), env_id)
        )
        policy = make_policy(agent, config, env_id)
    except FormulaError as err:
        fail(f"bad task formula: {err}")
    except (FileNotFoundError, ValueError, UnsolvableTask) as err:
        fail(str(err))
    if gif is not None and gif.suffix.lower() != ".gif":  # before the episode runs
        fail(f"cannot write {gif}: --gif takes a .gif file")
    if episode is not None:
        typer.echo(f"replaying episode {record} of {replay}: task {task}, seed {seed}")
    typer.echo(f"{checkpoint} on {env_id}; planner: {describe_planner(agent, config)}")
    world = make_batch(env_id, 1)
    world.reset(layouts=[layout])
    typer.echo(world.render_ansi(0))
    frames: list = []
    steps, success, history = run_episodes(
        agent, env_id, [layout], [formula], planner=policy, frames=frames, seeds=[seed]
    )
    for plan in history[0]:
        seq = " -> ".join(str(lit) for lit in plan.sequence) or "(nothing to reach: stay safe)"
        seq += f", hold {plan.hold}" if plan.hold is not None else ""
        where = getattr(plan.formula, "describe", plan.formula.__str__)()
        typer.echo(f"step {plan.step:3d}  task {where}  plan {seq}  V={plan.value:.3f}")
    exact = isinstance(world, ExactWorld)  # a grid's exact optimum, else the yardstick's bound
    visits = int(getattr(policy, "visits", [0])[0])
    if is_infinite(formula):  # a task that never ends: its accepting visits within the horizon
        verdict = "ran to the horizon" if success[0] else "VIOLATED"
        best = f" (exact maximum {optimum})" if exact else ""
        typer.echo(f"{verdict}: {visits} accepting visits in {int(steps[0])} steps{best}")
    else:
        verdict = "solved" if success[0] else "FAILED"
        what = "optimum" if exact else "lower bound"
        known = "" if optimum is None else f" ({what} {optimum})"  # None: your own env's
        typer.echo(f"{verdict} in {int(steps[0])} steps{known}")
    if episode is not None and episode.get("infinite") and "visits" in episode:
        same = (int(episode["visits"]), int(episode["steps"])) == (visits, int(steps[0]))
        typer.echo(
            f"the evaluation: {episode['visits']} accepting visits in {episode['steps']} steps"
            + ("" if same else " (a different result: other settings or code)")
        )
    elif episode is not None and "steps" in episode and "success" in episode:
        then = "solved" if episode["success"] else "FAILED"
        same = (bool(episode["success"]), int(episode["steps"])) == (bool(success[0]), steps[0])
        typer.echo(
            f"the evaluation: {then} in {episode['steps']} steps"
            + ("" if same else " (a different result: other settings or code)")
        )
    if gif:
        if exact or isinstance(world, GymBatch):  # a frame a step (your own env's too)
            data = imageio.mimsave("<bytes>", frames, format="GIF", duration=0.25, loop=0)
        else:  # a continuous world's 20 ms steps: every 4th, in real time
            data = imageio.mimsave("<bytes>", frames[::4], format="GIF", duration=0.08, loop=0)
        write_output(gif, data)
        typer.echo(f"wrote {gif}")
