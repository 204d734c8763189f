"""``fdo show``: draw a layout (a random one or a paper scenario) to a PNG and the terminal."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import imageio.v3 as iio
import typer

from fdo.cli.common import check_writable, fail, write_output


def show(
    env: Annotated[str, typer.Option(help="Env id or preset (letter, room, nav1-point, ...).")] = (
        "fdo/Letter-v0"
    ),
    seed: Annotated[int, typer.Option(min=0, help="Seed of the random layout.")] = 0,
    out: Annotated[
        Path, typer.Option(help="Where to write the PNG (with --controller, the GIF).")
    ] = Path("layout.png"),
    scenario: Annotated[
        str | None, typer.Option(help="A paper scenario (figure1, figure2) instead of --env.")
    ] = None,
    controller: Annotated[
        str | None,
        typer.Option(
            help="Navigation: a GIF of 'random' actions (300 steps) or the 'go-to-zone' "
            "controller visiting green, yellow and blue (up to 1000 steps), a frame every 4."
        ),
    ] = None,
) -> None:
    """Render a layout to a PNG and print it as text, with the optimum for a scenario; or a
    Navigation world driven by a controller, as a GIF."""
    if controller is not None:
        _controller_gif(env, seed, out, controller)
        return
    from fdo.envs import make_batch
    from fdo.envs.grid.scenarios import SCENARIOS
    from fdo.envs.registry import clip

    check_writable(out)
    if out.suffix.lower() != ".png":
        fail(f"cannot write {out}: --out takes a .png file")

    if scenario is not None:
        if scenario not in SCENARIOS:
            raise typer.BadParameter(
                f"unknown scenario {clip(scenario)!r}; known: {', '.join(SCENARIOS)}"
            )
        sc = SCENARIOS[scenario]
        world = sc.make_world()
        header = (
            f"{sc.name} ({sc.env_id}): task {sc.task}; optimal {sc.optimal_steps} steps, "
            f"myopic {sc.myopic_steps}\n{sc.description}"
        )
    else:
        try:
            world = make_batch(env, 1)
        except ValueError as err:
            raise typer.BadParameter(str(err)) from err
        world.reset(seed=seed)
        header = f"{env} seed {seed}: propositions {', '.join(world.propositions)}"
    write_output(out, iio.imwrite("<bytes>", world.render_rgb(0), extension=".png"))
    typer.echo(header)
    typer.echo(world.render_ansi(0), nl=False)
    typer.echo(f"wrote {out.resolve()}")


def _controller_gif(env: str, seed: int, out: Path, controller: str) -> None:
    import numpy as np

    from fdo.envs import make_batch
    from fdo.envs.nav import GoToZone, random_actions
    from fdo.viz.episode import controller_frames

    check_writable(out)
    if out.suffix.lower() != ".gif":
        fail(f"cannot write {out}: --controller draws a .gif file")
    if controller not in ("random", "go-to-zone"):
        fail(f"--controller {controller!r}: use 'random' or 'go-to-zone'")
    try:
        world = make_batch(env, 1)
    except ValueError as err:
        fail(str(err))
    if getattr(world, "action_kind", None) != "box" or not hasattr(world, "zones"):
        fail(f"--controller drives a Navigation world; {env} is not one")
    world.reset(seed=seed)
    if controller == "random":
        rng = np.random.default_rng(seed)
        frames = controller_frames(world, lambda: random_actions(rng, 1), 300)
    else:
        drive = GoToZone(world, ["green", "yellow", "blue"])
        frames = controller_frames(world, drive, 1000, stop=lambda: bool(drive.done[0]))
    write_output(
        out, iio.imwrite("<bytes>", np.stack(frames), extension=".gif", duration=80, loop=0)
    )
    typer.echo(f"wrote {out.resolve()}: {len(frames)} frames")
