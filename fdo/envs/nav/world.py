"""The batched Navigation world: ``B`` MuJoCo robots, each on its own plane of coloured zones.

Physics: one `mujoco.MjModel` (the robot, the floor, the walls if any) serves the whole batch;
each world's physics state is a row of a NumPy array, and a step is one `mujoco.rollout` call
that advances every row by ``robot.substeps`` physics steps (on ``nthread`` threads; 0 runs on
the calling thread). Each row starts the constraint solver cold (zero warm start), so a world's
future depends on its own state and actions only: env ``b`` of a batch and the single env
follow the same trajectory bit for bit. Zones do not collide; they are NumPy arrays, and the
lidar and the labels are computed from them for all worlds at once.

Observation (float32), in this order: the robot's sensors in Safety Gym's order (sorted by
name; the Car's rear-ball quaternion as a flattened 3x3 rotation matrix), one
``lidar_bins``-bin pseudo-lidar per colour in ``propositions`` order, then, with a
``boundary``, four wall sensors ``exp(-|x - b|), exp(-|x + b|), exp(-|y - b|), exp(-|y + b|)``.
See docs/nav.md for the index of every value.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import mujoco
import numpy as np
from mujoco import rollout

from fdo.envs.batching import fixed_layouts, reset_mask
from fdo.envs.labels import masks_of_indices
from fdo.envs.nav import lidar, render
from fdo.envs.nav.layout import NavLayout, check_layout, place_layout
from fdo.envs.nav.robots import ROBOTS, build_model, quat_to_mat, sensor_slices
from fdo.envs.nav.senses import NavSenses
from fdo.envs.nav.yardstick import step_lower_bound

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
_SENSOR_SIZE = {"ballquat_rear": 9}  # the quaternion is observed as a rotation matrix
# Bounds of the sensors that have them (the field is 0.5, a rotation matrix's entries are in
# [-1, 1]); accelerations and velocities get float32's range, lidar and wall sensors [0, 1].
_SENSOR_BOUND = {"magnetometer": 0.5, "ballquat_rear": 1.0}
_BIG = float(np.finfo(np.float32).max)
_TRAIL = 1000


class BatchedNavWorld:
    """``num_envs`` Navigation worlds (see `fdo.envs.nav.NavEnv` for the description).

    Args:
        num_envs: batch size ``B``.
        robot: ``"point"`` or ``"car"``.
        colours: the zone colours, which are the propositions.
        zones_per_colour: zones of each colour.
        radius: zone radius (m); a colour holds while the robot's centre is within it.
        extent: objects are placed in ``±extent`` (each shrunk by its keep-out).
        zone_keepout, robot_keepout: Safety Gym's placement keep-outs (m).
        walls: solid walls with inner faces at ``±walls`` (None: none).
        boundary: an invisible boundary at ``±boundary`` (None: none); crossing it is a failure
            (`failed`), and the observation gains four wall sensors.
        lidar_bins, lidar_gain, lidar_max_dist, lidar_alias: the pseudo-lidar (`lidar`).
        max_episode_steps: the episode limit advised to the task layer and trainer.
        nthread: MuJoCo rollout threads (0: the calling thread).
    """

    action_kind = "box"  # a vector of actuator commands per env (fdo.envs.protocol)

    binary_observations = False

    def __init__(
        self,
        num_envs: int = 1,
        robot: str = "point",
        colours: Sequence[str] = ("green", "yellow", "blue"),
        zones_per_colour: int = 2,
        radius: float = 0.25,
        extent: float = 2.5,
        zone_keepout: float = 0.55,
        robot_keepout: float = 0.4,
        walls: float | None = 2.5,
        boundary: float | None = None,
        lidar_bins: int = 16,
        lidar_gain: float = 1.0,
        lidar_max_dist: float | None = None,
        lidar_alias: bool = True,
        max_episode_steps: int = 1000,
        nthread: int = 0,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if robot not in ROBOTS:
            raise ValueError(f"robot must be one of {', '.join(ROBOTS)}, got {robot!r}")
        if len(set(colours)) != len(colours) or not colours:
            raise ValueError(f"colours must be distinct and non-empty, got {tuple(colours)}")
        if zones_per_colour < 1 or radius <= 0 or lidar_bins < 3:
            raise ValueError("need zones_per_colour >= 1, radius > 0 and lidar_bins >= 3")
        self.num_envs = int(num_envs)
        self.robot = ROBOTS[robot]
        self.propositions: tuple[str, ...] = tuple(colours)
        self.zone_colours = tuple(np.repeat(np.arange(len(colours)), zones_per_colour).tolist())
        self.radius, self.extent = float(radius), float(extent)
        self.zone_keepout, self.robot_keepout = float(zone_keepout), float(robot_keepout)
        self.walls, self.boundary = walls, boundary
        self.lidar_bins, self.lidar_gain = int(lidar_bins), float(lidar_gain)
        self.lidar_max_dist, self.lidar_alias = lidar_max_dist, bool(lidar_alias)
        self.max_episode_steps = int(max_episode_steps)
        self.nthread = int(nthread)
        self.rng = np.random.default_rng()

        self.model = build_model(self.robot, walls)
        slices = sensor_slices(self.model)
        self.sensor_layout = tuple((k, _SENSOR_SIZE.get(k, 3)) for k in self.robot.obs_keys)
        self._sensor_slices = [slices[k] for k in self.robot.obs_keys]
        n_sensors = sum(n for _, n in self.sensor_layout)
        n_lidar = len(colours) * self.lidar_bins
        self.observation_shape = (n_sensors + n_lidar + (4 if boundary is not None else 0),)
        self.nstate = mujoco.mj_stateSize(self.model, _STATE)
        self._qpos = slice(1, 1 + self.model.nq)  # FULLPHYSICS: time, qpos, qvel, act, ...
        B, Z = self.num_envs, len(self.zone_colours)
        self._state = np.zeros((B, self.nstate))
        self._sens = np.zeros((B, self.model.nsensordata))
        self._zones = np.zeros((B, Z, 2))
        self._groups = np.full((B, Z), -1, dtype=np.int64)
        self._radius = np.full(B, self.radius)
        self._layouts: list[NavLayout | None] = [None] * B
        self._fixed: list[NavLayout] | None = None
        self._trail = np.zeros((B, _TRAIL, 2))
        self._trail_len = np.zeros(B, dtype=np.int64)
        self._obs = np.zeros((B, *self.observation_shape), dtype=np.float32)
        self._labels = np.full(B, -1, dtype=np.int16)
        self._start_physics()

    # ----- pickling: the thread pool and MjData buffers are rebuilt -----

    def _start_physics(self) -> None:
        B, S = self.num_envs, self.robot.substeps
        self._pool = rollout.Rollout(nthread=self.nthread)
        self._datas = [mujoco.MjData(self.model) for _ in range(max(1, self.nthread))]
        self._models = [self.model] * B
        self._ctrl = np.zeros((B, S, self.model.nu))
        self._warm = np.zeros((B, self.model.nv))
        self._out_state = np.zeros((B, S, self.nstate))
        self._out_sens = np.zeros((B, S, self.model.nsensordata))

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        for key in ("_pool", "_datas", "_models"):
            state.pop(key)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._start_physics()

    def close(self) -> None:
        self._pool.close()

    # ----- spaces -----

    @property
    def observation_space(self) -> gym.spaces.Box:
        high = np.ones(self.observation_shape, dtype=np.float32)
        col = 0
        for key, size in self.sensor_layout:
            high[col : col + size] = _SENSOR_BOUND.get(key, _BIG)
            col += size
        low = np.zeros_like(high)
        low[:col] = -high[:col]
        return gym.spaces.Box(low, high, dtype=np.float32)

    def observation_slices(self) -> dict[str, slice]:
        """Where each block lies in an observation: every sensor of ``sensor_layout`` by name,
        ``"lidar"`` (the colour rings, ``len(propositions) * lidar_bins`` values in colour
        order) and, with a boundary, ``"walls"``."""
        out, col = {}, 0
        for key, size in self.sensor_layout:
            out[key] = slice(col, col + size)
            col += size
        n_lidar = len(self.propositions) * self.lidar_bins
        out["lidar"] = slice(col, col + n_lidar)
        if self.boundary is not None:
            out["walls"] = slice(col + n_lidar, col + n_lidar + 4)
        return out

    def senses(self) -> NavSenses:
        """What the robot senses, read back from observations (`fdo.envs.nav.senses`)."""
        return NavSenses.of(self)

    def step_lower_bound(self, sequences, b: int = 0) -> int | None:
        """The yardstick's bound on the steps world ``b`` needs to meet one of ``sequences``."""
        return step_lower_bound(self.get_layout(b), sequences, self.propositions, self.robot)

    def subgoal_channels(self) -> tuple[int, int, int]:
        """``(start, k, width)``: the observation keeps one ``width``-value block per
        proposition from column ``start``, in proposition order (here the colours' lidar
        rings), which the nets read as goal inputs (``goal_planes``)."""
        lidar = self.observation_slices()["lidar"]
        return lidar.start, len(self.propositions), self.lidar_bins

    @property
    def action_space(self) -> gym.spaces.Box:
        return gym.spaces.Box(-1.0, 1.0, (self.model.nu,), dtype=np.float32)

    # ----- layouts -----

    def generate_layout(self, rng: np.random.Generator) -> NavLayout:
        return place_layout(
            rng, self.zone_colours, self.radius, self.extent, self.zone_keepout, self.robot_keepout
        )

    def check_layout(self, layout: NavLayout) -> None:
        """Raise ValueError for a layout this world cannot hold (`layout.check_layout`)."""
        check_layout(layout, len(self.zone_colours), len(self.propositions))

    def get_layout(self, b: int) -> NavLayout:
        layout = self._layouts[b]
        if layout is None:
            raise RuntimeError("call reset() first")
        return layout

    # ----- the batched API -----

    def reset(
        self, seed: int | None = None, layouts: Sequence[NavLayout] | None = None
    ) -> np.ndarray:
        """New random layouts in every env (from ``self.rng``, reseeded by ``seed``), or the given
        fixed ``layouts`` (one per env; `reset_where` then re-installs them). The observations."""
        self._fixed = fixed_layouts(self, seed, layouts, self.check_layout)
        return self.reset_where(np.ones(self.num_envs, dtype=bool))

    def reset_where(self, mask: np.ndarray) -> np.ndarray:
        """Reset the envs where ``mask`` (B,) is true; returns the observations of all envs."""
        mask = reset_mask(mask, self.num_envs)
        for b in np.flatnonzero(mask):
            b = int(b)
            self._load(b, self._fixed[b] if self._fixed is not None else None)
        self._refresh()
        return self.observe()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Act in every env: ``actions (B, 2)`` in [-1, 1] (clipped, as Safety Gym does; NaN or
        inf raises ValueError). Returns ``(observations (B, D) float32, labels (B,) int64)``,
        each label the mask of the colour whose zone holds the robot (`fdo.envs.labels`)."""
        if self._layouts[0] is None:
            raise RuntimeError("call reset() before step()")
        actions = np.asarray(actions)
        if not (
            np.issubdtype(actions.dtype, np.floating) or np.issubdtype(actions.dtype, np.integer)
        ):
            raise ValueError(f"actions must be real numbers, got dtype {actions.dtype}")
        actions = actions.astype(np.float64)
        if actions.shape != (self.num_envs, self.model.nu):
            raise ValueError(
                f"actions must have shape ({self.num_envs}, {self.model.nu}), got {actions.shape}"
            )
        if not np.isfinite(actions).all():
            bad = "NaN" if np.isnan(actions).any() else "inf"
            env = int(np.flatnonzero(~np.isfinite(actions).all(axis=1))[0])
            raise ValueError(
                f"actions contain {bad} (env {env}): expected finite values in [-1, 1]"
            )
        self._ctrl[:] = np.clip(actions, -1.0, 1.0)[:, None, :]
        self._pool.rollout(
            self._models,
            self._datas,
            self._state,
            self._ctrl,
            nstep=self.robot.substeps,
            initial_warmstart=self._warm,
            state=self._out_state,
            sensordata=self._out_sens,
            skip_checks=True,
        )
        self._state[:] = self._out_state[:, -1]
        self._sens[:] = self._out_sens[:, -1]
        self._refresh()
        self._trail[np.arange(self.num_envs), self._trail_len % _TRAIL] = self.robot_xy()
        self._trail_len += 1
        return self._obs.copy(), masks_of_indices(self._labels)

    def observe(self) -> np.ndarray:
        """Observations ``(B, D)`` float32 of the current states."""
        return self._obs.copy()

    def labels(self) -> np.ndarray:
        """``(B,)`` int64 label masks: the colour whose zone holds each robot's centre (0:
        none)."""
        return masks_of_indices(self._labels)

    def symbols(self, b: int) -> frozenset[str]:
        lab = int(self._labels[b])
        return frozenset() if lab < 0 else frozenset((self.propositions[lab],))

    def failed(self) -> np.ndarray:
        """``(B,)`` bool: the robot stands on or beyond the ``boundary`` (all False without one).
        The batch does not end the episode; the task layer treats it as a failure."""
        if self.boundary is None:
            return np.zeros(self.num_envs, dtype=bool)
        return (np.abs(self.robot_xy()) >= self.boundary).any(axis=1)

    def robot_xy(self) -> np.ndarray:
        """``(B, 2)`` the robots' centres."""
        return self._state[:, self._qpos][:, :2].copy()

    def robot_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """``(pos (B, 3), mat (B, 3, 3))``: the robot bodies' positions and rotations."""
        qpos = self._state[:, self._qpos]
        if self.robot.free_joint:
            return qpos[:, :3], quat_to_mat(qpos[:, 3:7])
        yaw = qpos[:, 2]
        c, s = np.cos(yaw), np.sin(yaw)
        mat = np.zeros((self.num_envs, 3, 3))
        mat[:, 0, 0], mat[:, 0, 1], mat[:, 1, 0], mat[:, 1, 1], mat[:, 2, 2] = c, -s, s, c, 1.0
        pos = np.concatenate([qpos[:, :2], np.full((self.num_envs, 1), 0.1)], axis=1)
        return pos, mat

    def zones(self) -> tuple[np.ndarray, np.ndarray]:
        """``(centres (B, Z, 2), colours (B, Z))`` of every world's zones (colour -1: no zone)."""
        return self._zones.copy(), self._groups.copy()

    def headings(self) -> np.ndarray:
        """``(B,)`` the world angle of the direction each robot drives towards."""
        _, mat = self.robot_frame()
        d = mat[:, :2, :2] @ np.array(self.robot.heading_axis)
        return np.arctan2(d[:, 1], d[:, 0])

    # ----- rendering -----

    def render_rgb(self, b: int = 0, size: int = 256) -> np.ndarray:
        """``(size, size, 3)`` uint8 top-down picture of env ``b``: zones, the robot with its
        heading, and its trail since the reset (drawn in NumPy, no GL needed)."""
        n = min(int(self._trail_len[b]), _TRAIL)
        trail = np.roll(self._trail[b], -int(self._trail_len[b]) % _TRAIL, axis=0)[-n:]
        return render.rgb(self.get_layout(b), self.propositions, self.robot_xy()[b],
                          float(self.headings()[b]), trail, half=self.view_half,
                          walls=self.walls, boundary=self.boundary, size=size)  # fmt: skip

    def render_ansi(self, b: int = 0) -> str:
        return render.ansi(
            self.get_layout(b), self.propositions, self.robot_xy()[b], half=self.view_half
        )

    @property
    def view_half(self) -> float:
        """Half the side of the square the pictures show (m)."""
        return float(max(self.extent, self.walls or 0.0, self.boundary or 0.0)) + 0.2

    def physics_state(self, b: int) -> np.ndarray:
        """Env ``b``'s MuJoCo state (``mjSTATE_FULLPHYSICS``: time, qpos, qvel, act)."""
        return self._state[b].copy()

    # ----- checkpoints -----

    def state_dict(self) -> dict:
        """The batch's whole future as plain data: layouts, physics states, sensor readings
        and the generator (the trails for pictures are not kept)."""
        if any(layout is None for layout in self._layouts):
            raise RuntimeError("call reset() first")
        return {
            "rng": self.rng.bit_generator.state,
            "layouts": [layout.to_dict() for layout in self._layouts],
            "fixed": self._fixed is not None,
            "physics": self._state.tolist(),
            "sensordata": self._sens.tolist(),
        }

    def load_state_dict(self, state: dict) -> None:
        layouts = [NavLayout.from_dict(d) for d in state["layouts"]]
        physics = np.asarray(state["physics"], dtype=np.float64)
        sens = np.asarray(state["sensordata"], dtype=np.float64)
        if len(layouts) != self.num_envs or physics.shape != self._state.shape:
            raise ValueError(f"world state of {len(layouts)} envs for a batch of {self.num_envs}")
        if sens.shape != self._sens.shape:
            raise ValueError("world state holds sensor readings of another robot")
        for layout in layouts:
            self.check_layout(layout)
        self._fixed = list(layouts) if state["fixed"] else None
        for b, layout in enumerate(layouts):
            self._install(b, layout)
        self._state[:] = physics
        self._sens[:] = sens
        self._trail_len[:] = 0
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = state["rng"]
        self._refresh()

    # ----- internals -----

    def _install(self, b: int, layout: NavLayout) -> None:
        zones = layout.zone_array()
        self._zones[b] = 0.0
        self._zones[b, : len(zones)] = zones
        self._groups[b] = -1
        self._groups[b, : len(zones)] = layout.colours
        self._radius[b] = layout.radius
        self._layouts[b] = layout

    def _load(self, b: int, layout: NavLayout | None) -> None:
        if layout is None:
            layout = self.generate_layout(self.rng)
        self._install(b, layout)
        m, d = self.model, self._datas[0]
        mujoco.mj_resetData(m, d)
        x, y = layout.robot
        if self.robot.free_joint:
            half = layout.heading / 2
            d.qpos[:7] = (x, y, m.qpos0[2], np.cos(half), 0.0, 0.0, np.sin(half))
        else:
            d.qpos[:3] = (x, y, layout.heading)
        mujoco.mj_forward(m, d)
        mujoco.mj_getState(m, d, self._state[b], _STATE)
        self._sens[b] = d.sensordata
        self._trail[b, 0] = layout.robot
        self._trail_len[b] = 1

    def _refresh(self) -> None:
        """Observations, labels and trails of the current states."""
        pos, mat = self.robot_frame()
        xy = pos[:, :2]
        obs = self._obs
        col = 0
        for (key, size), sl in zip(self.sensor_layout, self._sensor_slices):
            values = self._sens[:, sl]
            if key == "ballquat_rear":
                values = quat_to_mat(values).reshape(self.num_envs, 9)
            obs[:, col : col + size] = values
            col += size
        ego = lidar.ego_xy(pos, mat, self._zones)
        rings = lidar.pseudo_lidar(
            ego,
            self._groups,
            len(self.propositions),
            self.lidar_bins,
            self.lidar_gain,
            self.lidar_max_dist,
            self.lidar_alias,
        )
        n_lidar = rings.shape[1] * rings.shape[2]
        obs[:, col : col + n_lidar] = rings.reshape(self.num_envs, n_lidar)
        col += n_lidar
        if self.boundary is not None:
            x, y, bd = xy[:, 0], xy[:, 1], self.boundary
            obs[:, col:] = np.exp(-np.abs(np.stack([x - bd, x + bd, y - bd, y + bd], axis=1)))
        inside = ((self._zones - xy[:, None]) ** 2).sum(-1) <= self._radius[:, None] ** 2
        inside &= self._groups >= 0
        first = inside.argmax(axis=1)
        hit = inside[np.arange(self.num_envs), first]
        self._labels[:] = np.where(hit, self._groups[np.arange(self.num_envs), first], -1)
