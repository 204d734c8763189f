"""GIFs of a random and a scripted (go-to-zone) controller on the Navigation world.

    python benchmarks/nav_gifs.py [--env fdo/Nav1-Point-v0] [--seed 0] [--out docs/images]

Writes ``nav-random.gif`` (300 steps of uniform random actions) and ``nav-scripted.gif`` (the
`GoToZone` controller visiting green, yellow and blue in turn, until done or 1000 steps). One
frame every 4 steps, 256 x 256 pixels, so each file stays well under 1.5 MB.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from fdo.envs import make_batch
from fdo.envs.nav import GoToZone, random_actions

EVERY, SIZE = 4, 256


def record(world, policy, steps: int, stop=None) -> list[np.ndarray]:
    frames = [world.render_rgb(0, size=SIZE)]
    for t in range(steps):
        world.step(policy())
        if t % EVERY == EVERY - 1:
            frames.append(world.render_rgb(0, size=SIZE))
        if stop is not None and stop():
            break
    frames.append(world.render_rgb(0, size=SIZE))
    return frames


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--env", default="fdo/Nav1-Point-v0")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("docs/images"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    world = make_batch(args.env, 1)

    world.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    frames = record(world, lambda: random_actions(rng, 1), 300)
    _write(args.out / "nav-random.gif", frames)

    world.reset(seed=args.seed)
    control = GoToZone(world, ["green", "yellow", "blue"])
    frames = record(world, control, 1000, stop=lambda: bool(control.done[0]))
    _write(args.out / "nav-scripted.gif", frames)


def _write(path: Path, frames: list[np.ndarray]) -> None:
    iio.imwrite(path, np.stack(frames), duration=EVERY * 20, loop=0)
    print(f"wrote {path}: {len(frames)} frames, {path.stat().st_size / 1e6:.2f} MB")


if __name__ == "__main__":
    from _cli import run

    run(main)
