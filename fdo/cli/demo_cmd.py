"""``fdo demo``: a trained agent solves a handful of unseen tasks, beside the exact optimum."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from fdo.cli.common import check_writable, device_option, fail, resolve_device_option
from fdo.cli.planner_options import describe_planner, resolve_planner, with_planner_options


@with_planner_options
def demo(
    checkpoint: Path = typer.Option(Path("checkpoints/letter.pt"), help="agent to run"),
    episodes: int = typer.Option(8, min=1, help="unseen tasks, each on a fresh layout"),
    tasks: str = typer.Option("recursive", help="'dnf', 'recursive' or a formula"),
    seed: int = typer.Option(2024, min=0, help="seed of the layouts and tasks"),
    env: str | None = typer.Option(None, help="world (default: the one trained on)"),
    out: Path = typer.Option(Path("demo"), help="folder for the picture and animation"),
    device: str = device_option(),
    planner: dict | None = None,
) -> None:
    """Solve unseen tasks zero-shot; print agent steps vs. optimal steps; draw one episode."""
    import imageio.v2 as imageio

    from fdo.agents import load_agent
    from fdo.envs import ExactWorld, make_batch
    from fdo.evaluate import summarize
    from fdo.evaluate.zero_shot import (
        UnsolvableTask,
        draw_episode,
        episode_records,
        episode_seed,
        make_policy,
        propositions_of,
        resolve_world,
        run_episodes,
        task_sampler,
    )
    from fdo.logic import FormulaError, is_infinite
    from fdo.viz import draw_path, episode_figure

    check_writable(out, directory=True)
    torch_device = resolve_device_option(device)
    seeds = [episode_seed(seed, i) for i in range(episodes)]
    try:
        agent = load_agent(checkpoint, torch_device)
        env_id = resolve_world(agent, env, str(checkpoint))
        config = resolve_planner(agent, planner or {})
        policy = make_policy(agent, config, env_id)
        sample = task_sampler(tasks, propositions_of(agent), env_id)
        drawn = [draw_episode(env_id, s, sample) for s in seeds]
    except FormulaError as err:
        fail(f"bad task formula: {err}")
    except (FileNotFoundError, ValueError, UnsolvableTask) as err:
        fail(str(err))
    frames, cells = [], []
    grid = isinstance(make_batch(env_id, 1), ExactWorld)  # else continuous: a trail picture
    steps, success, history = run_episodes(
        agent,
        env_id,
        [d[0] for d in drawn],
        [d[1] for d in drawn],
        planner=policy,
        frames=frames,
        cells=cells if grid else None,
        seeds=seeds,
    )
    table = Table(title=f"{agent.config.method} agent on {env_id}: unseen {tasks} tasks")
    infinite = is_infinite(drawn[0][1])  # a task that never ends: accepting visits
    cols = ("task", "solved", "agent steps", "optimal steps" if grid else "lower bound")
    if infinite:
        cols = ("task", "violated", "accepting visits", "exact maximum" if grid else "steps")
    for col in cols:
        table.add_column(col)
    records = episode_records(
        agent.config, policy, [d[1] for d in drawn], seeds, [d[2] for d in drawn], steps, success
    )
    for r in records:
        if infinite:
            shown = str(r.max_visits if r.max_visits is not None else r.steps)
            table.add_row(r.task, "no" if r.success else "yes", str(r.visits), shown)
            continue
        shown = "–" if r.optimal_steps is None else str(r.optimal_steps)  # none: your own env
        table.add_row(r.task, "yes" if r.success else "no", str(r.steps), shown)
    console = Console()
    console.print(table)
    summary = summarize(records)
    figure = "mean optimality" if grid else "mean bound / steps (the yardstick's lower bound)"
    if infinite:
        best = f", visits / exact maximum {summary.optimality[0]:.2f}" if grid else ""
        console.print(
            f"accepting visits {summary.visits[0]:.2f} per episode, violation rate "
            f"{summary.violation[0]:.2f}{best}"
        )
    elif all(d[2] is None for d in drawn):  # your own Gymnasium env: no optimum to report
        console.print(f"success {summary.success[0]:.2f}")
    else:
        console.print(f"success {summary.success[0]:.2f}, {figure} {summary.optimality[0]:.2f}")
    console.print(f"planner: {describe_planner(agent, config)}")
    replaced = [n for n in ("episode.png", "episode.gif") if (out / n).exists()]
    out.mkdir(parents=True, exist_ok=True)
    world = make_batch(env_id, 1)
    world.reset(layouts=[drawn[0][0]])
    title = f"{drawn[0][1]}: {'solved' if success[0] else 'failed'} in {int(steps[0])} steps"
    if infinite:
        title = f"{drawn[0][1]}: {int(policy.visits[0])} accepting visits in {int(steps[0])} steps"
    if grid:
        shape = world.get_layout(0).shape
        picture = draw_path(frames[0], cells, shape)
        px = picture.shape[0] / shape[0]
        start, end = ((px * (r + 0.5), px * (c + 0.5)) for r, c in (cells[0], cells[-1]))
        picture = episode_figure(picture, title, start=start, end=end)
        imageio.mimsave(out / "episode.gif", frames, duration=0.25, loop=0)
    else:  # the last frame draws the robot's trail; the GIF shows every 4th 20 ms step
        from fdo.envs.nav.render import COLOURS

        legend = {p: COLOURS.get(p, (150, 150, 150)) for p in world.propositions}
        legend["robot (end)"] = (200, 30, 30)
        picture = episode_figure(frames[-1], title + " (grey: its path)", legend=legend)
        imageio.mimsave(out / "episode.gif", frames[::4], duration=0.08, loop=0)
    imageio.imwrite(out / "episode.png", picture)
    plans = "; ".join(" -> ".join(map(str, p.sequence)) for p in history[0])
    console.print(f"episode 1 ({drawn[0][1]}): plans {plans}")
    again = f" (replacing the {' and '.join(replaced)} there)" if replaced else ""
    console.print(f"wrote {out / 'episode.png'} and {out / 'episode.gif'}{again}")
