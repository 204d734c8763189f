"""The agent: option critics Q_g(s, a; xi), multi-step value V(s; xi), their lagged copies, and
the sequence-value that the planner and the adversarial curriculum rank sequences by."""

from __future__ import annotations

import copy

import torch

from fdo.agents.export import AgentBase
from fdo.envs import make_batch, resolve_env_id
from fdo.nets import OptionCritic, SequenceValue
from fdo.nets.device import as_device_tensor


class DQNAgent(AgentBase):
    FORMAT = "fdo-agent-v2"
    EXECUTOR = "options"
    """How tasks are executed (`fdo.evaluate.zero_shot.make_policy`): Algorithm 2 on a grid."""
    EXTRA = ("kappa", "planner")
    kappa: float | None = None
    """Unsafe-action threshold fitted to this critic (``fdo.planner.safety.calibrate_kappa``)."""
    planner: dict | None = None
    """The planner settings the agent ships with (``fdo.planner.PlannerConfig`` fields, e.g.
    ``{"score": "q", "symmetric": True}``): the defaults of ``fdo eval`` / ``solve`` / ``demo``."""

    @classmethod
    def formats(cls) -> tuple[str, ...]:
        return (cls.FORMAT, "fdo-agent-v1")  # v1: the same without planner settings

    def build(self) -> None:
        config, obs_shape, n_actions = self.config, self.obs_shape, self.n_actions
        future = config.has_future
        planes = dict(goal_planes=config.goal_planes, letter_channels=())
        if config.goal_planes:  # which observation channels mark the letters
            planes["letter_channels"] = make_batch(resolve_env_id(config.env), 1).letter_channels
        self.q = OptionCritic(
            obs_shape,
            self.space.n,
            n_actions,
            config.encoder,
            use_future=future,
            hidden=config.hidden,
            gcn_steps=config.gcn_steps,
            bf16=config.dqn.cnn_bf16,
            **planes,
        )
        self.q_target = copy.deepcopy(self.q).requires_grad_(False)
        if config.has_value:
            self.v = SequenceValue(
                obs_shape,
                self.space.n,
                config.encoder,
                hidden=config.hidden,
                gcn_steps=config.gcn_steps,
                bf16=config.dqn.cnn_bf16,
                **planes,
            )
            self.v_target = copy.deepcopy(self.v).requires_grad_(False)
        else:
            self.v = self.v_target = None

    # ------------------------------------------------------------------ helpers
    def sync_targets(self) -> None:
        self.q_target.load_state_dict(self.q.state_dict())
        if self.v is not None:
            self.v_target.load_state_dict(self.v.state_dict())

    def tensor(self, x, dtype=None) -> torch.Tensor:
        """An input (NumPy or a tensor) on the agent's device."""
        return as_device_tensor(x, self.device, dtype)

    def q_values(self, obs, sequences, target: bool = False) -> torch.Tensor:
        """Q_{xi[0]}(s, .; xi[1:]) for remaining sequences xi (padded; xi[0] must exist)."""
        seq = self.tensor(sequences, torch.long)
        net = self.q_target if target else self.q
        return net(self.tensor(obs), seq[:, 0], seq[:, 1:])

    def sequence_value(self, obs, sequences, target: bool = False) -> torch.Tensor:
        """How good it is to follow xi from s: what the planner (Alg. 2 line 5) maximises and the
        adversarial scheme (A.10) minimises. V(s; xi) for FDO; max_a Q_{xi[0]}(s, a; xi[1:]) in the
        No-value ablation; for the myopic Option baseline, which has no value of a whole sequence,
        max_a Q_{xi[0]}(s, a) discounted by a step per further subgoal (ties go to shorter
        sequences).
        Empty sequences are worth 0."""
        seq = self.tensor(sequences, torch.long)
        obs_t = self.tensor(obs)
        empty = seq[:, 0] == self.space.pad
        if self.v is not None:
            net = self.v_target if target else self.v
            return net(obs_t, seq)
        goal = seq[:, 0].clamp(max=self.space.n - 1)
        net = self.q_target if target else self.q
        value = net(obs_t, goal, seq[:, 1:]).max(1).values
        if self.config.myopic:
            rest = (seq[:, 1:] != self.space.pad).sum(1)
            value = value * self.config.gamma ** rest.float()
        return torch.where(empty, torch.zeros_like(value), value)
