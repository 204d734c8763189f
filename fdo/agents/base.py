"""The machinery every learner shares: batched stepping, episode bookkeeping, the optimiser
step, health checks and the state a resumable checkpoint holds.

A learner is a subclass that says what differs (after Stable-Baselines3's ``BaseAlgorithm``:
one loop, the learning per algorithm):

  action_size / parameters   the agent's action output, what the optimiser steps
  make_agent / make_buffer   its nets and its memory (a replay ring, or a rollout)
  make_episode_arrays        its own per-env episode arrays
  start_episodes             what an episode is conditioned on (a subgoal sequence, a task)
  conditions / act           what the policy sees besides the observation; the actions
  record_step                what a step stores, and which episodes it ended
  store_episode              what a finished episode leaves behind (replay rows, HER)
  ready / run_updates        when learning starts, and the learning due after a step

Two layers fill in the learning: ``fdo.agents.off_policy.layer`` (a replay, epsilon-greedy Q,
lagged copies: the DQN learners) and ``fdo.agents.on_policy.layer`` (a rollout, a Gaussian, PPO).
The world is any batch with the world protocol of ``fdo.envs`` (``reset(seed)``,
``reset_where(mask)``, ``step(actions) -> (obs, labels)``, ``state_dict``); nothing here
knows grids or robots.

The ``device`` (`fdo.nets.device`: the CPU unless asked) is where the agent's nets and the
optimiser's state live; the worlds, the replay and the rollout stay NumPy on the CPU, and a
learner moves a batch to the device where it enters a net (``self.tensor``). It is a run option,
not part of the config: a run resumes on any device.
"""

from __future__ import annotations

import abc
import fcntl
import os
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from fdo.agents.config import TrainConfig
from fdo.agents.options.curriculum import Curriculum
from fdo.envs import BatchedWorld, make_batch, resolve_env_id
from fdo.nets.device import resolve_device, to_cpu


class TrainingError(RuntimeError):
    """A run that cannot go on (a non-finite loss, gradient or weight): stop loudly."""


@dataclass
class Stats:
    env_steps: int = 0
    updates: int = 0
    episodes: int = 0
    successes: int = 0
    relabelled: int = 0
    critic_loss: float = float("nan")
    """The option critics' last loss: Q_g's TD loss (DQN, eq. 5), V_g's regression (PPO)."""
    v_loss: float = float("nan")
    last_eval: int = -1
    """Env steps of the last completed zero-shot evaluation (-1: none yet)."""
    started: float = field(default_factory=time.time)
    recent: list = field(default_factory=list)  # [success, steps] of the last episodes


def crossed(before: int, after: int, every: int) -> int:
    """How many multiples of ``every`` lie in (before, after]: the updates due in a step."""
    return after // every - before // every


def make_world(config: TrainConfig, num_envs: int) -> BatchedWorld:
    return make_batch(resolve_env_id(config.env), num_envs)


def to_tensor(x: np.ndarray) -> torch.Tensor:
    """A numpy array as a tensor a weights-only checkpoint can hold (a copy)."""
    return torch.from_numpy(np.ascontiguousarray(x).copy())


class BaseTrainer(abc.ABC):
    """All the state of one training run; ``fdo.agents.checkpoint`` saves it as plain data."""

    def __init__(self, config: TrainConfig, device: str | torch.device | None = None):
        self.config = c = config
        self.device = resolve_device(device)
        torch.manual_seed(c.seed)
        self.rng = np.random.default_rng(c.seed)
        self.world = make_world(c, c.num_envs)
        self.n_actions = self.action_size()
        self.agent = self.make_agent().to(self.device)  # initialised on the CPU, then moved
        self.optimizer = torch.optim.Adam(
            self.parameters(), lr=c.lr, eps=c.adam_eps, betas=c.adam_betas, fused=True
        )
        self.buffer = self.make_buffer()
        self.curriculum = self.make_curriculum()
        self.stats = Stats()
        self.limit = self.world.max_episode_steps
        B = c.num_envs
        self.ep_obs = np.zeros(
            (B, self.limit + 1, *self.world.observation_shape), dtype=self.obs_dtype
        )
        self.ep_actions = np.zeros((B, self.limit, *self.action_shape), dtype=self.action_dtype)
        self.ep_len = np.zeros(B, dtype=np.int64)
        self.make_episode_arrays()
        self.obs = self.world.reset(seed=c.seed)
        self.start_episodes(np.ones(B, dtype=bool))

    obs_dtype = np.uint8
    """How episodes keep observations (the grid worlds' are 0/1 planes; float for robots)."""
    action_dtype = np.int64
    action_shape: tuple[int, ...] = ()
    """One action's shape in the episode arrays: () for a Discrete index, (d,) for a Box."""
    evaluable = True
    """Whether the zero-shot evaluator (the planner) can run this learner's agent."""

    # ------------------------------------------------------------------ what a learner says
    @abc.abstractmethod
    def action_size(self) -> int:
        """The size of the agent's action output (and ``action_shape``, if not ())."""

    @abc.abstractmethod
    def make_agent(self): ...

    @abc.abstractmethod
    def make_buffer(self): ...

    def make_episode_arrays(self) -> None:  # noqa: B027 (optional hook)
        """A learner's own per-env episode arrays (``self.limit`` steps long)."""

    def make_curriculum(self) -> Curriculum:
        c = self.config
        return Curriculum(c.max_level, c.level_threshold, c.level_window)

    @abc.abstractmethod
    def parameters(self) -> list[torch.nn.Parameter]:
        """What the optimiser steps."""

    @abc.abstractmethod
    def start_episodes(self, mask: np.ndarray) -> None:
        """Begin a new episode in the envs of ``mask`` (their first frame is ``self.obs``)."""

    @abc.abstractmethod
    def conditions(self):
        """What the policy is conditioned on in every env (sequences, formulas)."""

    @abc.abstractmethod
    def act(self, obs: np.ndarray, conditions) -> np.ndarray:
        """The action of every env (what the episode arrays store)."""

    @abc.abstractmethod
    def record_step(self, labels: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Store what step ``t`` (per env) brought; returns (success, terminal) per env."""

    @abc.abstractmethod
    def store_episode(self, b: int, n: int, success: bool, terminal: bool) -> None:
        """Env ``b``'s episode of ``n`` steps is over: keep what learning needs of it."""

    @abc.abstractmethod
    def ready(self) -> bool:
        """Whether updates may start (a warm replay, a full rollout)."""

    @abc.abstractmethod
    def run_updates(self, before: int) -> None:
        """The learning due for the env steps (before, now] (each gradient step's loss through
        `optimizer_step`)."""

    # ------------------------------------------------------------------ the loop
    def world_action(self, actions: np.ndarray) -> np.ndarray:
        """What the world receives for the actions ``act`` chose (and the episode stores)."""
        return actions

    def step(self) -> None:
        """One step of every env of the batch, the episodes it ended, and the updates due."""
        B = self.config.num_envs
        actions = self.act(self.obs, self.conditions())
        obs, labels = self.world.step(self.world_action(actions))
        rows, t = np.arange(B), self.ep_len.copy()
        self.ep_actions[rows, t] = actions
        self.ep_obs[rows, t + 1] = obs
        self.ep_len += 1
        success, terminal = self.record_step(labels, t)
        done = terminal | (self.ep_len >= self.limit)
        self.obs = obs
        for b in np.flatnonzero(done):
            self._finish_episode(int(b), bool(success[b]), bool(terminal[b]))
        if done.any():
            self.obs = self.world.reset_where(done)
            self.start_episodes(done)
        before = self.stats.env_steps
        self.stats.env_steps += B
        if self.ready():
            self.run_updates(before)

    def _finish_episode(self, b: int, success: bool, terminal: bool) -> None:
        n = int(self.ep_len[b])
        st = self.stats
        self.curriculum.record(success)
        st.episodes += 1
        st.successes += success
        st.recent = (st.recent + [(success, n)])[-self.config.level_window :]
        self.store_episode(b, n, success, terminal)

    def tensor(self, a: np.ndarray) -> torch.Tensor:
        """A NumPy array of the learner's memory as a tensor on the run's device (on the CPU
        the array itself, no copy)."""
        return torch.from_numpy(a).to(self.device)

    def optimizer_step(self, loss: torch.Tensor) -> None:
        """Backpropagate ``loss``, clip the gradient norm, step Adam; a non-finite loss or
        gradient stops the run (the last checkpoint stays the last good one)."""
        if not torch.isfinite(loss):
            self._diverged(f"the loss is {float(loss.detach())}")
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        params = [p for g in self.optimizer.param_groups for p in g["params"]]
        norm = torch.nn.utils.clip_grad_norm_(params, self.config.grad_clip, foreach=True)
        if not torch.isfinite(norm):
            self._diverged(f"the gradient norm is {float(norm)}")
        self.optimizer.step()
        self.stats.updates += 1

    def check_health(self) -> None:
        """Every weight finite (called before a checkpoint is written)."""
        for name, p in self.agent.state_dict().items():
            if p.is_floating_point() and not torch.isfinite(p).all():
                self._diverged(f"weight {name} is not finite")

    def _diverged(self, what: str) -> None:
        raise TrainingError(
            f"training diverged at {self.stats.env_steps:,} env steps (update "
            f"{self.stats.updates:,}): {what}; lr={self.config.lr:g}, "
            f"grad_clip={self.config.grad_clip:g}. The last checkpoint written is the last good "
            "state; lower --lr to go on."
        )

    # ------------------------------------------------------------------ checkpoint state
    def state_dict(self) -> dict:
        """Everything a bit-identical resume needs, as tensors and plain containers, all on the
        CPU (the agent's export and the optimiser's state too: a resume may be on any device;
        the optimiser's state moves to its weights' device when it is loaded)."""
        n = int(self.ep_len.max()) + 1  # frames in flight; the rest of ep_obs is stale
        return {
            "stats": asdict(self.stats),
            "rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "world": self.world.state_dict(),
            "obs": to_tensor(self.obs),
            "agent": self.agent.export(),
            "optimizer": to_cpu(self.optimizer.state_dict()),
            "buffer": self.buffer.state_dict(),
            "curriculum": self.curriculum.state_dict(),
            "episodes": {
                "obs": to_tensor(self.ep_obs[:, :n]),
                "actions": to_tensor(self.ep_actions),
                "len": to_tensor(self.ep_len),
                **self.episode_state(),
            },
        }

    def load_state_dict(self, state: dict) -> None:
        stats = dict(state["stats"])
        if "q_loss" in stats:  # a checkpoint written before the field's rename
            stats["critic_loss"] = stats.pop("q_loss")
        self.stats = Stats(**{**stats, "recent": list(stats["recent"])})
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        self.world.load_state_dict(state["world"])
        self.obs = state["obs"].numpy().copy()
        self.agent.load_export(state["agent"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.buffer.load_state_dict(state["buffer"])
        self.curriculum.load_state_dict(state["curriculum"])
        ep = state["episodes"]
        frames = ep["obs"].numpy()
        self.ep_obs[:, : frames.shape[1]] = frames
        self.ep_actions[:] = ep["actions"].numpy()
        self.ep_len[:] = ep["len"].numpy()
        self.load_episode_state(ep)
        if getattr(self.world, "restarts_episodes", False):  # your own Gymnasium env: its
            self.obs = self.world.observe()  # episodes cannot resume, they start again
            self.start_episodes(np.ones(self.config.num_envs, dtype=bool))

    def progress_extra(self) -> dict:
        """A learner's own columns of progress.csv, after the shared ones (none here)."""
        return {}

    def episode_state(self) -> dict:
        """A learner's own per-episode arrays, for the checkpoint (tensors, plain data)."""
        return {}

    def load_episode_state(self, state: dict) -> None:  # noqa: B027 (optional hook)
        """The inverse of `episode_state`."""


# ---------------------------------------------------------------------- a run's process
@contextmanager
def run_lock(out_dir: Path):
    """Hold ``out_dir/.lock`` for the run: two trainers in one directory would corrupt each
    other's logs and checkpoints. The lock is the kernel's (flock): a killed run releases it.
    The holder removes the file on release (no stale lock naming a finished run's pid), so a
    process that opened it just before may lock a file no longer at ``.lock``: after the flock
    it checks that ``.lock`` still names the file it locked, and else starts again."""
    path = out_dir / ".lock"
    while True:
        fh = path.open("a+")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            owner = fh.read().strip() or "another process"
            fh.close()
            raise TrainingError(
                f"{out_dir} is in use by another fdo train ({owner}); wait for it or use "
                "another --out"
            ) from None
        except BaseException:
            fh.close()
            raise
        try:
            same = os.path.samestat(os.fstat(fh.fileno()), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        fh.close()  # the holder removed it after this open: lock the file at .lock now
    try:
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()}\n")
        fh.flush()
        yield
    finally:
        path.unlink(missing_ok=True)  # while still holding it: see above
        fh.close()


SECOND_SIGNAL_INTERRUPTS = True
"""Whether a second SIGINT / SIGTERM during a training step interrupts it at once (a user's
second Ctrl-C), losing what the run did since its last checkpoint. An experiment grid's pool
worker turns it off: the grid asks it once to stop, and a signal to the whole process group (a
scheduler's SIGTERM) may reach it too, so any number of signals means one stop; the grid kills
a worker that must stop at once."""


class _DeferredInterrupt:
    """SIGINT / SIGTERM that arrive inside a training step wait for the step to finish, so the
    run saves a whole state on the way out instead of losing everything since its last
    checkpoint (a PPO update is most of a run's time). A second signal during the same step
    interrupts at once, unless ``SECOND_SIGNAL_INTERRUPTS`` is off: then every signal after the
    first is ignored, and the run stops after its step and saves. Installed only in the main
    thread (where Python delivers signals)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.stepping, self.pending, self.stopping, self._old = False, None, False, {}

    def install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in self.SIGNALS:
            if signal.getsignal(sig) is signal.SIG_IGN:
                continue  # a background job ignores Ctrl-C: keep it so
            self._old[sig] = signal.signal(sig, self._handle)

    def uninstall(self) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}

    def _handle(self, signum, frame) -> None:
        if not SECOND_SIGNAL_INTERRUPTS and (self.stopping or self.pending is not None):
            return  # on its way out already: let it finish the step and save
        if self.stepping and self.pending is None:
            self.pending = signum
            return
        self.stopping = True
        raise KeyboardInterrupt(signal.Signals(signum).name)

    def deliver(self) -> None:
        if self.pending is not None:
            signum, self.pending, self.stopping = self.pending, None, True
            raise KeyboardInterrupt(signal.Signals(signum).name)
