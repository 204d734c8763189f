"""Top-down pictures without GL, the text map, and ``fdo show`` on a Navigation id."""

import os
import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest
from typer.testing import CliRunner

from fdo.cli.main import app
from fdo.envs.nav import BatchedNavWorld, NavLayout
from fdo.envs.nav.render import COLOURS


def pixel(world_xy, half, size):
    x, y = world_xy
    return int((half - y) / (2 * half) * size), int((x + half) / (2 * half) * size)


def test_picture_shows_zones_robot_and_trail():
    world = BatchedNavWorld(1, colours=("green", "blue"), zones_per_colour=1)
    layout = NavLayout.make([(1.0, 1.0), (-1.5, 0.5)], [0, 1], 0.25, (-1.0, -1.0), 0.0)
    world.reset(layouts=[layout])
    for _ in range(60):
        world.step(np.array([[1.0, 0.0]]))
    img = world.render_rgb(0, size=200)
    half = world.view_half
    assert img.shape == (200, 200, 3) and img.dtype == np.uint8
    green = img[pixel((1.0, 1.0), half, 200)].astype(int)
    assert green[1] > green[0] + 50 and green[1] > green[2] + 50
    blue = img[pixel((-1.5, 0.5), half, 200)].astype(int)
    assert blue[2] > blue[0] + 50 and tuple(COLOURS["blue"]) != tuple(COLOURS["green"])
    r, c = pixel(world.robot_xy()[0] - (0.06, 0.0), half, 200)  # behind its heading line
    assert tuple(img[r, c]) == (200, 30, 30)  # the robot
    r0, c0 = pixel((-0.6, -1.0), half, 200)  # passed on the way: the trail
    assert img[r0, c0].astype(int).sum() < 3 * 200
    text = world.render_ansi(0)
    assert text.count("@") == 1 and "g" in text and "b" in text


def test_fdo_show_draws_a_navigation_world(tmp_path):
    out = tmp_path / "nav.png"
    args = ["show", "--env", "fdo/Nav1-Point-v0", "--seed", "2", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert iio.imread(out).shape == (256, 256, 3) and "@" in result.output
    assert "green, yellow, blue" in result.output


MUJOCO_PICTURE = """
import numpy as np
from fdo.envs import make_batch
from fdo.envs.nav.mujoco_view import render_mujoco
world = make_batch("nav1-point", 1)
world.reset(seed=0)
img = render_mujoco(world, 0, size=64)
assert img.shape == (64, 64, 3) and img.dtype == np.uint8 and img.std() > 5
print("ok")
"""


def test_mujocos_own_picture_where_gl_exists():
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    run = subprocess.run(
        [sys.executable, "-c", MUJOCO_PICTURE], env=env, capture_output=True, text=True
    )
    if run.returncode != 0 and ("OpenGL" in run.stderr or "EGL" in run.stderr):
        pytest.skip(f"no GL backend here: {run.stderr.strip().splitlines()[-1]}")
    assert run.returncode == 0 and "ok" in run.stdout, run.stderr
