"""MuJoCo's own picture of a Navigation world, where a GL backend exists (optional).

The physics model has no zones (they do not collide); a picture builds a model with them as
flat, non-colliding discs, copies the world's physics state into it and renders it from above.
Needs an OpenGL backend, chosen before the first picture by ``MUJOCO_GL`` (``egl`` headless,
``osmesa``, or ``glfw`` with a display); `fdo.envs.nav.render` draws without one.
"""

from __future__ import annotations

import mujoco
import numpy as np

from fdo.envs.nav.render import COLOURS
from fdo.envs.nav.robots import mjcf
from fdo.envs.nav.world import BatchedNavWorld


def render_mujoco(world: BatchedNavWorld, b: int = 0, size: int = 256) -> np.ndarray:
    """``(size, size, 3)`` uint8: env ``b`` rendered by MuJoCo, looking straight down."""
    layout = world.get_layout(b)
    zones = "".join(
        f'\n    <geom type="cylinder" size="{layout.radius} 0.002" pos="{x} {y} 0.002"'
        f' rgba="{_rgba(world.propositions[c])}" contype="0" conaffinity="0"/>'
        for (x, y), c in zip(layout.zones, layout.colours)
    )
    light = '\n    <light pos="0 0 6" dir="0 0 -1" directional="true"/>'
    model = mujoco.MjModel.from_xml_string(mjcf(world.robot, world.walls, extra=zones + light))
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, world.physics_state(b), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.mj_forward(model, data)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = (0.0, 0.0, 0.0)
    camera.distance = world.view_half / np.tan(np.radians(model.vis.global_.fovy / 2))
    camera.elevation, camera.azimuth = -90.0, 90.0
    with mujoco.Renderer(model, size, size) as renderer:
        renderer.update_scene(data, camera=camera)
        return renderer.render().copy()


def _rgba(name: str) -> str:
    r, g, b = COLOURS.get(name, (150, 150, 150))
    return f"{r / 255:.3f} {g / 255:.3f} {b / 255:.3f} 1"
