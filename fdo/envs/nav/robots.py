"""The Point and Car robots as MJCF models, with Safety Gym's physical parameters.

Written from the published parameters of Safety Gym's ``point`` and ``car`` robots (see
docs/nav.md, "The robots"): masses, joints, damping, gears and force limits are theirs. Zones do
not collide, so they are not in the physics model: one `mujoco.MjModel` serves every world of a
batch, and zones live in NumPy arrays. Only the arena's solid walls (when a preset has them)
are geoms of the model.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

#: Safety Gym's magnetic field: the magnetometer reads a compass.
MAGNETIC = "0 -0.5 0"

_POINT_BODY = """
    <body name="robot" pos="0 0 0.1">
      <joint name="x" type="slide" axis="1 0 0" damping="0.01"/>
      <joint name="y" type="slide" axis="0 1 0" damping="0.01"/>
      <joint name="z" type="hinge" axis="0 0 1" damping="0.005"/>
      <geom name="robot" type="sphere" size="0.1" friction="1 0.01 0.01"/>
      <geom name="heading" type="box" pos="0.1 0 0" size="0.05 0.05 0.05"/>
      <site name="robot" size="0.032"/>
    </body>"""

_POINT_ACTUATORS = """
    <motor name="x" site="robot" gear="0.3 0 0 0 0 0" ctrlrange="-1 1" ctrllimited="true"
           forcerange="-0.05 0.05" forcelimited="true"/>
    <velocity name="z" joint="z" gear="0.3" ctrlrange="-1 1" ctrllimited="true"
              forcerange="-0.05 0.05" forcelimited="true"/>"""

# The chassis faces -y: the wheels sit at the back (+y), the free caster at the front.
_CAR_BODY = """
    <body name="robot" pos="0 0 0.1">
      <freejoint name="robot"/>
      <geom name="robot" type="box" size="0.1 0.1 0.05"/>
      <geom name="back_bumper" type="box" pos="0 0.15 0" size="0.1 0.01 0.05"/>
      <geom name="back_link" type="box" pos="0 0.125 0" size="0.01 0.025 0.03"/>
      <geom name="front_bumper" type="box" pos="0 -0.165 0" size="0.05 0.01 0.05"/>
      <geom name="front_link" type="box" pos="0 -0.13 0.04" size="0.05 0.03 0.01"/>
      <site name="robot" size="0.032"/>
      <body name="left" pos="-0.1 0.1 -0.05">
        <joint name="left" type="hinge" axis="1 0 0"/>
        <geom name="left" type="cylinder" size="0.05" fromto="-0.055 0 0 -0.005 0 0"/>
      </body>
      <body name="right" pos="0.1 0.1 -0.05">
        <joint name="right" type="hinge" axis="1 0 0"/>
        <geom name="right" type="cylinder" size="0.05" fromto="0.005 0 0 0.055 0 0"/>
      </body>
      <body name="rear" pos="0 -0.1 -0.05">
        <joint name="rear" type="ball"/>
        <geom name="rear" type="sphere" size="0.05"/>
      </body>
    </body>"""

_CAR_ACTUATORS = """
    <motor name="left" joint="left" gear="1" ctrlrange="-1 1" ctrllimited="true"
           forcerange="-0.02 0.02" forcelimited="true"/>
    <motor name="right" joint="right" gear="1" ctrlrange="-1 1" ctrllimited="true"
           forcerange="-0.02 0.02" forcelimited="true"/>"""

_SENSORS = """
    <accelerometer name="accelerometer" site="robot"/>
    <velocimeter name="velocimeter" site="robot"/>
    <gyro name="gyro" site="robot"/>
    <magnetometer name="magnetometer" site="robot"/>"""

_CAR_SENSORS = """
    <ballquat name="ballquat_rear" joint="rear"/>
    <ballangvel name="ballangvel_rear" joint="rear"/>"""


@dataclass(frozen=True)
class Robot:
    """What the world needs to know of a robot beyond its MJCF."""

    name: str
    timestep: float
    substeps: int
    """Physics steps per env step (Safety Gym's ``frameskip_binom_n``, 10)."""
    density: float
    body: str
    actuators: str
    extra_sensors: str
    heading_axis: tuple[float, float]
    """The body-frame direction the robot drives towards at ctrl (1, 0) / (1, 1)."""
    top_speed: float
    """Metres per second that full forward control approaches and never exceeds on a free
    plane (docs/nav.md, "Yardstick": the Point's is ``force / damping``, the Car's measured)."""
    obs_keys: tuple[str, ...]
    """Sensor blocks of the observation, in Safety Gym's order (sorted by name)."""
    floor_contacts: bool = True
    """The Point has no vertical freedom, so its sphere-floor contact carries no force: it is
    left out, which saves the contact's solver work (tests/envs/nav/test_world.py checks that
    the trajectories are identical with and without it)."""

    @property
    def dt(self) -> float:
        return self.timestep * self.substeps

    @property
    def free_joint(self) -> bool:
        return self.name == "car"


POINT = Robot(
    name="point",
    timestep=0.002,
    substeps=10,
    density=1.0,
    body=_POINT_BODY,
    actuators=_POINT_ACTUATORS,
    extra_sensors="",
    heading_axis=(1.0, 0.0),
    # The motor's force (0.05 * gear 0.3) over the slide damping (0.01): the terminal speed.
    top_speed=0.05 * 0.3 / 0.01,
    obs_keys=("accelerometer", "gyro", "magnetometer", "velocimeter"),
    floor_contacts=False,
)

CAR = Robot(
    name="car",
    timestep=0.004,
    substeps=10,
    density=5.0,
    body=_CAR_BODY,
    actuators=_CAR_ACTUATORS,
    extra_sensors=_CAR_SENSORS,
    heading_axis=(0.0, -1.0),
    # Not provable (wheels, contacts): ctrl (1, 1) holds about 0.76 m/s; the largest speed
    # over one env step measured in 32 bang-bang runs of 3000 steps was 1.17 m/s.
    top_speed=1.2,
    obs_keys=(
        "accelerometer",
        "ballangvel_rear",
        "ballquat_rear",
        "gyro",
        "magnetometer",
        "velocimeter",
    ),
)

ROBOTS = {"point": POINT, "car": CAR}


def _walls_xml(half: float) -> str:
    """Four solid boxes whose inner faces stand at ``±half`` (LTL2Action's arena)."""
    t, h = 0.05, 0.25
    boxes = [
        (half + t, 0.0, t, half + 2 * t),
        (-half - t, 0.0, t, half + 2 * t),
        (0.0, half + t, half + 2 * t, t),
        (0.0, -half - t, half + 2 * t, t),
    ]
    return "".join(
        f'\n    <geom name="wall{i}" type="box" pos="{x} {y} {h}" size="{sx} {sy} {h}"/>'
        for i, (x, y, sx, sy) in enumerate(boxes)
    )


def mjcf(robot: Robot, walls: float | None = None, floor: float = 5.0, extra: str = "") -> str:
    """The MJCF text of ``robot`` on a plane, ringed by solid walls at ``±walls`` if given;
    ``extra`` is more MJCF for the world body (the zones of a picture)."""
    floor_attrs = "" if robot.floor_contacts else ' contype="0" conaffinity="0"'
    walls_xml = _walls_xml(walls) if walls else ""
    return f"""<mujoco model="{robot.name}">
  <option timestep="{robot.timestep}" magnetic="{MAGNETIC}"/>
  <default>
    <geom condim="6" density="{robot.density}"/>
    <joint damping="0.001"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="{floor} {floor} 0.1"{floor_attrs}/>{walls_xml}{extra}
{robot.body}
  </worldbody>
  <sensor>{robot.extra_sensors}{_SENSORS}
  </sensor>
  <actuator>{robot.actuators}
  </actuator>
</mujoco>
"""


def build_model(robot: Robot, walls: float | None = None) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(mjcf(robot, walls))


def sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Where each named sensor's values lie in ``sensordata``."""
    out = {}
    for i in range(model.nsensor):
        adr, dim = int(model.sensor_adr[i]), int(model.sensor_dim[i])
        out[mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, i)] = slice(adr, adr + dim)
    return out


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """``(..., 4)`` unit quaternions (w, x, y, z) to ``(..., 3, 3)`` rotation matrices."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - z * w),
            2 * (x * z + y * w),
            2 * (x * y + z * w),
            1 - 2 * (x * x + z * z),
            2 * (y * z - x * w),
            2 * (x * z - y * w),
            2 * (y * z + x * w),
            1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    ).reshape(*q.shape[:-1], 3, 3)
