"""The on-policy learners' settings: the ``ppo`` section of a `fdo.agents.config.TrainConfig`
(a world with Box actions). Defaults are Table 1; where the paper leaves a choice open, the
field says what we chose, and docs/methods/options-ppo.md why."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from fdo.agents.fields import one_of, widths_check

MAX_PPO_STEPS = 1_048_576
"""The longest rollout (``ppo_steps``), 512x Table 1's: its rows are allocated up front."""
SQUASHES = ("clip", "tanh")
ACTOR_MEANS = ("linear", "tanh")
V_TARGETS = ("eq2", "lambda")


@dataclass
class PPOConfig:
    """The settings of the continuous worlds' PPO learners (the on-policy layer; Table 1): the
    ``ppo`` section of a `TrainConfig` whose world has Box actions."""

    ppo_steps: int = 2048
    """Env steps per PPO update (Table 1: 2048), summed over the ``num_envs`` worlds: a rollout
    is ppo_steps / num_envs steps of every world (a multiple is required)."""
    ppo_minibatch: int = 256
    """PPO minibatch size (Table 1: 256)."""
    ppo_epochs: int = 4
    """Passes over each rollout (not in Table 1). 4, Brax's PPO default, where SB3, CleanRL and
    DeepLTL take 10: the updates are most of a run's time (docs/methods/options-ppo.md, "The loop";
    docs/benchmarks.md, "How fast does PPO train on Navigation?")."""
    gae_lambda: float = 0.95
    """GAE lambda (Table 1: 0.95); the trace is cut where an option ends
    (docs/methods/options-ppo.md, "Eq. 4, on-policy")."""
    ent_coef: float = 0.01
    """Entropy bonus coefficient (Table 1: 0.01)."""
    vf_coef: float = 0.5
    """Value loss coefficient (Table 1: 0.5), for the option critic and the multi-step V."""
    clip_eps: float = 0.2
    """PPO's ratio clipping epsilon (Table 1: 0.2)."""
    her_is_clip: float = 1.0
    """Truncation of the importance weight pi_old(a | s; xi') / mu(a | s; xi) of a hindsight-
    relabelled row in the policy loss (not in the paper: how relabelled data enters an on-policy
    update, docs/methods/options-ppo.md, "HER in an on-policy update")."""
    max_std: float | None = None
    """Upper bound of the actor's standard deviation (a sigmoid; None: unbounded, softplus, as
    DeepLTL's actor). Not in the paper: the worlds clip actions to [-1, 1], and the entropy
    bonus widens an unbounded std past the clip (docs/methods/options-ppo.md,
    "Departures from the paper")."""
    action_squash: str = "clip"
    """How the actor's Gaussian sample becomes the world's action: ``clip`` (the world clips it
    to [-1, 1]; the paper's form) or ``tanh`` (a squashed Gaussian, a = tanh(u), whose entropy
    bonus is the squashed action's and so bounded). Not in the paper (docs/methods/options-ppo.md,
    "Departures from the paper")."""
    entropy_std_cap: float | None = None
    """The entropy bonus counts each action dimension's std only up to this (None, ``none`` at
    the command line: the whole Gaussian's entropy, the paper's; clipped actions only; the
    Navigation presets set 1.0). Past the cap the bonus stops widening the std, which with a
    linear mean and clipped actions it otherwise does without end, the mean growing with it
    (docs/methods/options-ppo.md, "Departures from the paper"). Not in the paper."""
    actor_mean: str = "linear"
    """The actor's mean: ``linear`` (a linear layer on the Tanh head) or ``tanh`` (that layer
    through a Tanh, so the mean stays in the action box, as DeepLTL's actor). With a linear
    mean and clipped actions, mean and std can grow together without changing what the world
    gets, and the entropy bonus drives them there (docs/methods/options-ppo.md,
    "Departures from the paper")."""
    obs_norm: bool = True
    """Normalise observations by running mean and variance, clipped to +-10 (CleanRL's recipe,
    not in the paper; the statistics change only between updates)."""
    perception_hidden: tuple[int, ...] = (256, 256)
    """Perception MLP of vector observations (A.9, Navigation: [256, 256], ReLU)."""
    v_target: str = "eq2"
    """What the multi-step value V(s; xi) regresses to: ``eq2``, the paper's eq. 2 on the
    episodes finished since the last update (the max of the bootstrap at the next subgoal and
    the Monte Carlo return to the end), or ``lambda``, the on-policy TD(lambda) return of the
    whole remaining sequence on the rollout's own rows (the trace runs across option
    boundaries and is cut only where an episode ends; lambda = ``gae_lambda``). ``lambda`` is
    not in the paper: with sampled Gaussian actions eq. 2's max of two noisy returns, and its
    keeping V^-(s; xi) where the next subgoal is never reached, make V optimistic at the option
    boundary where eq. 4 reads it. The ``nav1-point`` preset sets it (docs/methods/options-ppo.md,
    "v_target lambda")."""
    rings_raw: bool = False
    """With ``goal_planes`` on a continuous world: the lidar rings' columns pass the observation
    normaliser unchanged (their values lie in [0, 1]) instead of being standardised with the
    rest. Not in the paper; off (docs/methods/options-ppo.md, "Goal rings")."""

    def checks(self) -> dict[str, tuple[bool, str]]:
        """Each field's test and what it must be, for the message that refuses it."""
        c = self
        return {
            "ppo_steps": (
                1 <= c.ppo_steps <= MAX_PPO_STEPS,
                f"in 1..{MAX_PPO_STEPS:,} (a rollout row takes about 1 kB)",
            ),
            "ppo_minibatch": (
                0 < c.ppo_minibatch <= c.ppo_steps,
                f">= 1 and must not exceed ppo_steps={c.ppo_steps!r}",
            ),
            "ppo_epochs": (c.ppo_epochs >= 1, ">= 1"),
            "gae_lambda": (0.0 <= c.gae_lambda <= 1.0, "in [0, 1]"),
            "ent_coef": (c.ent_coef >= 0, ">= 0"),
            "vf_coef": (c.vf_coef > 0, "> 0"),
            "clip_eps": (0.0 < c.clip_eps < 1.0, "in (0, 1)"),
            "her_is_clip": (c.her_is_clip > 0, "> 0"),
            "max_std": (c.max_std is None or c.max_std > 0.01, "> 0.01 or none (unbounded)"),
            "action_squash": (c.action_squash in SQUASHES, one_of(SQUASHES)),
            "actor_mean": (c.actor_mean in ACTOR_MEANS, one_of(ACTOR_MEANS)),
            "entropy_std_cap": (
                c.entropy_std_cap is None or (c.entropy_std_cap > 0 and c.action_squash == "clip"),
                "> 0 with action_squash='clip', or none (a tanh-squashed Gaussian's entropy "
                "is bounded already)",
            ),
            "v_target": (c.v_target in V_TARGETS, one_of(V_TARGETS)),
            "perception_hidden": widths_check(c.perception_hidden),
        }


PPO_FIELDS = tuple(f.name for f in dataclasses.fields(PPOConfig))
"""The settings of the ``ppo`` section."""
