"""Algorithm 2 in a continuous world (Navigation): the same plan / progress / re-plan loop as
`fdo.planner.mpc`, with the options' Gaussian policies in place of greedy Q, and a rule of its
own for line 8's "avoid unsafe symbols".

Lines 3-5 and 12-14 are unchanged: decompose the live task into its subgoal sequences, rank
them by V(s; xi) (``PPOAgent.sequence_value``; ``score q``: by the first option's critic) and
run the first option of the best, pi_{xi*[0]}(. | s; xi*[1:]), sampled (``stochastic``) or with
its mean.

Line 8's mask. On a grid the planner masks the actions whose critic value Q_q(s, a; empty) of
reaching an unsafe symbol q crosses kappa. The on-policy options have no Q(s, a): their critic
is V_g(s; xi), which cannot tell two actions apart. So the mask here is a *shield* built from
what the robot itself observes:

* a one-step model of the robot's own motion, ``[v_x, v_y, w_z]' = [v_x, v_y, w_z, a, 1] W``
  in its body frame (velocimeter and gyro), fitted by least squares to a short random-action
  run of the same world (`MotionModel.fit`); it knows nothing of the zones or the task;
* the zones to avoid and the option's subgoal read back from their lidar rings
  (the world's ``senses().zones``, `fdo.envs.nav.senses`);
* candidate actions: the option's own, samples of its Gaussian and the 9 corners, edge
  midpoints and centre of the action box; each is held for ``shield_horizon`` steps through
  the model, and a candidate is *safe* if the predicted path keeps ``shield_margin`` metres
  outside every zone to avoid (whose radius the task's membership rule gives);
* in a bounded world (PointLtl2's ±3.3, which ends an episode as a failure) also inside the
  boundary: the robot's position comes from the four wall sensors and its heading from the
  magnetometer (a compass), so the path can be put in the world frame (``senses().pose``).

The option's own action is kept whenever it is safe, so the shield never touches an episode
that is not about to enter a zone to avoid. Otherwise the planner takes the safe candidate
whose path comes closest to the way round (`waypoint`: the tangent point of the nearest zone
in the way to the subgoal); with nothing safe, the one whose path keeps the largest clearance.
docs/methods/options-ppo.md ("Executing tasks in a continuous world") records what else was
tried; ``fdo eval --no-avoid-unsafe`` measures the shield against no mask.
"""

from __future__ import annotations

import functools

import numpy as np
import torch

from fdo.envs import make_batch
from fdo.logic import FALSE
from fdo.nets.rows import padded
from fdo.planner.config import PlannerConfig
from fdo.planner.mpc import OptionPlanner


class MotionModel:
    """The robot's body-frame velocity one env step ahead, linear in its present velocity and
    the action: ``state = (v_x, v_y, w_z)``, ``state' = [state, a, 1] @ W``."""

    def __init__(self, weights: np.ndarray, senses):
        self.W, self.senses = np.asarray(weights, dtype=np.float64), senses
        self.dt = float(senses.dt)

    def state(self, obs: np.ndarray) -> np.ndarray:
        """``(B, 3)``: the body-frame velocity (m/s) and yaw rate (rad/s) in raw observations."""
        return self.senses.body_velocity(obs)

    @classmethod
    @functools.cache
    def fit(cls, env_id: str, worlds: int = 32, steps: int = 300, seed: int = 0) -> MotionModel:
        """Least squares on a run of random actions, each held for 1-20 steps (so that both
        steady motion and changes are in the data)."""
        world = make_batch(env_id, worlds)
        rng = np.random.default_rng(seed)
        model = cls(np.zeros((6, 3)), world.senses())
        obs = world.reset(seed=seed)
        action = rng.uniform(-1, 1, (worlds, 2))
        left = rng.integers(1, 21, worlds)
        xs, ys = [], []
        for _ in range(steps):
            change = left <= 0
            action[change] = rng.uniform(-1, 1, (int(change.sum()), 2))
            left[change] = rng.integers(1, 21, int(change.sum()))
            left -= 1
            before = model.state(obs)
            obs, _ = world.step(action)
            xs.append(np.concatenate([before, action, np.ones((worlds, 1))], axis=1))
            ys.append(model.state(obs))
        world.close()
        X, Y = np.concatenate(xs), np.concatenate(ys)
        model.W = np.linalg.lstsq(X, Y, rcond=None)[0]
        return model

    def paths(self, state: np.ndarray, actions: np.ndarray, horizon: int) -> np.ndarray:
        """``(M, horizon, 2)``: where robots in ``state (M, 3)`` holding ``actions (M, 2)`` will
        be after 1..horizon steps, in the body frame they have now."""
        a = np.clip(actions, -1.0, 1.0)
        M = len(state)
        const = np.concatenate([a, np.ones((M, 1))], axis=1)
        pos, yaw, s = np.zeros((M, 2)), np.zeros(M), state.copy()
        out = np.zeros((M, horizon, 2))
        for h in range(horizon):  # over the few look-ahead steps, batched over candidates
            s = _rows_matmul(np.concatenate([s, const], axis=1), self.W)
            c, sn = np.cos(yaw), np.sin(yaw)
            pos = pos + self.dt * np.stack(
                [c * s[:, 0] - sn * s[:, 1], sn * s[:, 0] + c * s[:, 1]], 1
            )
            yaw = yaw + self.dt * s[:, 2]
            out[:, h] = pos
        return out


def _rows_matmul(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``x (M, K) @ w (K, N)`` summed in the order of K for every row, so that a row's result
    does not depend on the others (BLAS picks its kernel by ``M``: `fdo.nets.rows`)."""
    out = x[:, 0, None] * w[0]
    for k in range(1, x.shape[1]):
        out = out + x[:, k, None] * w[k]
    return out


_CLEARANCE = 0.1
"""Metres the way round an unsafe zone keeps beyond the shield's margin."""


def waypoint(goal: np.ndarray, zones: np.ndarray, radius: float) -> np.ndarray:
    """Where to head (robot frame, the robot at the origin) for ``goal`` past discs of
    ``radius`` at ``zones (Z, 2)``: the goal itself if the straight way is clear; else the
    tangent point of the nearest disc in the way, on the side nearer the goal's direction (a
    robot inside a disc heads along its rim, away from its centre, towards the goal's side)."""
    dist = np.hypot(*goal)
    if len(zones) == 0 or dist < 1e-9:
        return goal
    u = goal / dist
    along = zones @ u
    off = np.abs(zones @ np.array([-u[1], u[0]]))
    blocking = (along > 0) & (along < dist) & (off < radius)
    inside = np.hypot(zones[:, 0], zones[:, 1]) <= radius
    blocking |= inside
    if not blocking.any():
        return goal
    k = np.flatnonzero(blocking)[np.argmin(np.hypot(*zones[blocking].T))]
    c = zones[k]
    d = np.hypot(*c)
    side = np.sign(c[0] * goal[1] - c[1] * goal[0]) or 1.0  # towards the goal's side
    if d <= radius:  # already within the inflated disc: along the rim, away from the centre
        away = -c / max(d, 1e-9)
        tangent = np.array([-away[1], away[0]]) * side
        return 0.3 * (away + tangent) / np.sqrt(2)
    alpha = np.arcsin(radius / d) * side
    rot = np.array([[np.cos(alpha), -np.sin(alpha)], [np.sin(alpha), np.cos(alpha)]])
    return rot @ c / d * np.sqrt(d * d - radius * radius)


class ContinuousOptionPlanner(OptionPlanner):
    """Algorithm 2 for a batch of episodes of a Navigation world ``env_id`` (`OptionPlanner`'s
    ``reset`` / ``act`` / ``observe``), acting with ``(B, 2)`` continuous actions. A world with
    Box actions but no ``senses`` (your own Gymnasium env) runs the options unshielded."""

    def __init__(self, agent, env_id: str, config: PlannerConfig | None = None):
        config = PlannerConfig() if config is None else config
        if not isinstance(config, PlannerConfig):
            raise TypeError(f"config must be a PlannerConfig, got {type(config).__name__}")
        if config.symmetric or config.kappa is not None:
            raise ValueError(
                "planner settings symmetric and kappa are for grid agents: a continuous option "
                "agent avoids zones with the shield (shield_*)"
            )
        self.config, self.agent, self.critic, self.space = config, agent, agent, agent.space
        self.kappa = None
        world = make_batch(env_id, 1)
        sensed = hasattr(world, "senses")
        self.senses = world.senses() if sensed else None  # the world's seam: nothing of it
        # is imported here; a world without senses (your own env) runs without a shield
        self.radius = self.senses.radius if sensed else None
        self.boundary = self.senses.boundary if sensed else None
        world.close()
        self.motion = MotionModel.fit(env_id) if sensed else None
        self.shielded = 0
        """Actions the shield changed since ``reset`` (the option's mean was unsafe)."""

    def reset(self, formulas, seeds=None) -> None:
        super().reset(formulas, seeds)
        self.seeds = list(range(len(formulas)) if seeds is None else (int(s) for s in seeds))
        self.shielded = 0

    def _values(self, obs: np.ndarray, seqs: np.ndarray) -> np.ndarray:
        # every row as it would be alone (fdo.nets.rows): an episode's plan is its own
        return padded(super()._values, obs, seqs)

    def _first_option_values(self, obs: np.ndarray, seqs: np.ndarray) -> torch.Tensor:
        """``score q``: the first option's critic V_{xi[0]}(s; xi[1:]), what the No-value ablation
        ranks by (the on-policy options have no Q(s, a))."""
        return self.agent.first_option_value(obs, seqs)

    def fail(self, mask: np.ndarray) -> None:
        """End the episodes of ``mask`` as failures (the robot left a bounded world)."""
        for b in np.flatnonzero(mask):
            self.formulas[b] = FALSE

    def _goal_colours(self, b: int) -> list[int]:
        """The colours that reach the running option's subgoal ``plans[b][0]``."""
        lit = self.plans[b][0]
        props = self.space.propositions
        if lit.negated:
            return [i for i, p in enumerate(props) if p != lit.name]
        return [props.index(lit.name)]

    # ------------------------------------------------------------------ line 8
    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        envs = np.array(self._acting(obs), dtype=np.int64)
        actions = np.zeros((len(obs), self.agent.n_actions), dtype=np.float64)
        if len(envs) == 0:
            return actions
        seqs = self._encode([self.option_sequence(self.plans[b]) for b in envs])
        mean, std = padded(
            lambda o, q: self.agent.distribution(self.agent.features(o), q), obs[envs], seqs
        )  # every row as it would be alone (fdo.nets.rows): an episode acts as it would alone
        mean, std = mean.cpu().numpy().astype(np.float64), std.cpu().numpy().astype(np.float64)
        if self.config.stochastic:  # the option's Gaussian, as in training
            noise = np.stack([self.rngs[e].standard_normal(mean.shape[1]) for e in envs])
            mean = mean + std * noise
        actions[envs] = self.agent.to_world(mean)
        if self.config.avoid_unsafe and self.senses is not None:
            bounded = self.boundary is not None
            rows = [i for i, b in enumerate(envs) if self.unsafe[b] or bounded]
            if rows:
                rows = np.array(rows)
                actions[envs[rows]] = self._shield(
                    obs[envs[rows]], envs[rows], mean[rows], std[rows]
                )
        return actions

    def _shield(self, obs: np.ndarray, envs: np.ndarray, mean: np.ndarray, std: np.ndarray):
        """The actions of ``envs`` (which have unsafe colours, or a boundary) after the shield."""
        c = self.config
        M, A = mean.shape
        points, found = self.senses.zones(obs)
        unsafe = [points[i, self.unsafe[b]][found[i, self.unsafe[b]]] for i, b in enumerate(envs)]
        ways = np.zeros((M, 2))  # where to head: the way round the unsafe zones to the subgoal
        for i, b in enumerate(envs):  # over shielded episodes, zones batched
            goals = points[i, self._goal_colours(b)][found[i, self._goal_colours(b)]]
            if len(goals):
                goal = goals[np.argmin(np.hypot(goals[:, 0], goals[:, 1]))]
                ways[i] = waypoint(goal, unsafe[i], self.radius + c.shield_margin + _CLEARANCE)
        # each episode's own draws (its seed and the step), whatever else is in the batch
        noise = np.stack(
            [
                np.random.default_rng([c.seed, self.seeds[b], self.t]).standard_normal(
                    (c.shield_samples, A)
                )
                for b in envs
            ]
        )
        box = np.array([(x, y) for x in (-1.0, 0.0, 1.0) for y in (-1.0, 0.0, 1.0)])
        samples = mean[:, None] + std[:, None] * noise
        cands = np.concatenate(
            [
                self.agent.to_world(mean[:, None]),
                self.agent.to_world(samples),
                np.broadcast_to(box, (M, 9, A)),
            ],
            axis=1,
        )  # (M, K, A)
        K = cands.shape[1]
        paths = self.motion.paths(
            np.repeat(self.motion.state(obs), K, axis=0), cands.reshape(M * K, A), c.shield_horizon
        )
        paths = paths.reshape(M, K, c.shield_horizon, 2)
        clearance = np.full((M, K), np.inf)
        for i in range(M):
            if len(unsafe[i]):
                d = np.linalg.norm(paths[i, :, :, None] - unsafe[i][None, None], axis=-1)
                clearance[i] = d.min(axis=(1, 2)) - self.radius
        if self.boundary is not None:  # the path in the world frame, inside the boundary
            pos, yaw = self.senses.pose(obs)
            c_, s_ = np.cos(yaw)[:, None, None], np.sin(yaw)[:, None, None]
            wx = pos[:, 0, None, None] + c_ * paths[..., 0] - s_ * paths[..., 1]
            wy = pos[:, 1, None, None] + s_ * paths[..., 0] + c_ * paths[..., 1]
            inside = self.boundary - np.maximum(np.abs(wx), np.abs(wy)).max(axis=2)
            clearance = np.minimum(clearance, inside)
        to_way = np.linalg.norm(paths - ways[:, None, None], axis=-1).min(axis=2)
        safe = clearance > c.shield_margin
        # The option's own action if safe; else the safe candidate whose path comes closest to
        # the way round; with nothing safe, the one that keeps the largest clearance.
        rank = np.where(safe, -to_way, -np.inf)
        rank[:, 0] = np.where(safe[:, 0], np.inf, -np.inf)
        best = np.where(safe.any(1), rank.argmax(1), clearance.argmax(1))
        self.shielded += int((best != 0).sum())
        return cands[np.arange(M), best]
