"""The learners' own settings: the ``dqn`` and ``ppo`` sections of a `fdo.agents.config.TrainConfig`
(whichever the world trains with; the other is None). Defaults are Table 2 (the grids' DQN)
and Table 1 (Navigation's PPO); where the paper leaves a choice open, the field says what we
chose and why.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

MAX_BUFFER = 100_000_000
"""The largest replay (``buffer_size``), 100x Table 2's: its rows are allocated up front."""
MAX_PPO_STEPS = 1_048_576
"""The longest rollout (``ppo_steps``), 512x Table 1's: its rows are allocated up front."""
MAX_WIDTH, MAX_LAYERS = 8192, 16
"""The widest and deepest MLP (``hidden``, ``perception_hidden``)."""
SQUASHES = ("clip", "tanh")
ACTOR_MEANS = ("linear", "tanh")
V_TARGETS = ("eq2", "lambda")


def _one_of(allowed: tuple[str, ...]) -> str:
    return "one of " + ", ".join(repr(a) for a in allowed)


def widths_check(widths: tuple[int, ...]) -> tuple[bool, str]:
    """The test and requirement of an MLP's hidden widths."""
    ok = 1 <= len(widths) <= MAX_LAYERS and all(1 <= h <= MAX_WIDTH for h in widths)
    return ok, f"1 to {MAX_LAYERS} widths, each in 1..{MAX_WIDTH}"


@dataclass
class DQNConfig:
    """The settings of the grid worlds' DQN learners (the off-policy layer; Table 2): the
    ``dqn`` section of a `TrainConfig` whose world has discrete actions."""

    learning_starts: int = 10_000
    """Env steps collected before the first update (not in the paper; standard DQN warm-up)."""
    batch_size: int = 256
    """Batch size for training options (Q)."""
    eps_init: float = 0.75
    eps_final: float = 0.05
    eps_fraction: float = 0.5
    """Table 2's 'exploration epsilon factor 0.5', read as the fraction of total_steps over which
    epsilon decays linearly from eps_init to eps_final (the paper does not define it)."""
    q_update_every: int = 10
    """Env steps between updates of Q (Table 2: 10 Letter, 5 Room)."""
    v_update_every: int = 10
    """Env steps between updates of V (Table 2: 10 Letter, 5 Room)."""
    target_update_every: int = 2000
    """Env steps between copies of the online nets into the lagged ones (Table 2: 2000 / 1500)."""
    buffer_size: int = 1_000_000
    """Replay capacity in transitions (Table 2: 1e6)."""
    double_q: bool = False
    """Double-DQN targets. The paper cites Van Hasselt et al. 2016 only for its lagged networks;
    off: the worlds are deterministic with four actions (little over-estimation to correct), and
    the extra forward pass costs time (docs/benchmarks.md)."""
    q_return_bound: bool = False
    """Raise each Q target (eq. 4) to the return the stored trajectory got where that return is
    exact (a lower bound of Q in a deterministic world; He et al. 2017), so a long lucky path
    reaches its first step at once. Not in the paper (docs/agent.md, "Return bound")."""
    v_q_floor: bool = False
    """Raise each V target (eq. 2) to the lagged critic's greedy value max_a Q^-_{xi[0]}(s, a;
    xi[1:]). Not in the paper: eq. 2 learns V from epsilon-greedy, relabelled returns, so V lags
    the options and eq. 4 pays them that low value (docs/agent.md, "V floor")."""
    cnn_bf16: bool = False
    """Run the CNN's convolutions in bfloat16 (autocast; weights, GCN and MLP stay float32).
    Pays off on large views (Room's agent-centred 17x17) on CPUs with AMX / AVX512-BF16."""

    def checks(self) -> dict[str, tuple[bool, str]]:
        """Each field's test and what it must be, for the message that refuses it."""
        c = self
        return {
            "learning_starts": (c.learning_starts >= 0, ">= 0"),
            "batch_size": (
                0 < c.batch_size <= c.buffer_size,
                f">= 1 and must not exceed buffer_size={c.buffer_size!r}",
            ),
            "eps_init": (
                0.0 <= c.eps_final <= c.eps_init <= 1.0,
                f"in [eps_final, 1] (eps_final={c.eps_final!r}, which must be >= 0)",
            ),
            "eps_fraction": (0.0 < c.eps_fraction <= 1.0, "in (0, 1]"),
            "q_update_every": (c.q_update_every > 0, ">= 1"),
            "v_update_every": (c.v_update_every > 0, ">= 1"),
            "target_update_every": (c.target_update_every > 0, ">= 1"),
            "buffer_size": (
                1 <= c.buffer_size <= MAX_BUFFER,
                f"in 1..{MAX_BUFFER:,} (a replay row takes 100 to 600 bytes)",
            ),
        }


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
    """Passes over each rollout (not in Table 1). 4, Brax's PPO default: the updates are 2/3 of a
    run's time at 4 and the run 2.2x slower at 10 (SB3's, CleanRL's and DeepLTL's value;
    docs/benchmarks.md, "How fast does PPO train on Navigation?")."""
    gae_lambda: float = 0.95
    """GAE lambda (Table 1: 0.95); the trace is cut where an option ends (docs/agent.md)."""
    ent_coef: float = 0.01
    """Entropy bonus coefficient (Table 1: 0.01)."""
    vf_coef: float = 0.5
    """Value loss coefficient (Table 1: 0.5), for the option critic and the multi-step V."""
    clip_eps: float = 0.2
    """PPO's ratio clipping epsilon (Table 1: 0.2)."""
    her_is_clip: float = 1.0
    """Truncation of the importance weight pi_old(a | s; xi') / mu(a | s; xi) of a hindsight-
    relabelled row in the policy loss (not in the paper: how relabelled data enters an on-policy
    update, docs/agent.md, "Navigation: options trained with PPO")."""
    max_std: float | None = None
    """Upper bound of the actor's standard deviation (a sigmoid; None: unbounded, softplus, as
    DeepLTL's actor). Not in the paper: the worlds clip actions to [-1, 1], and the entropy
    bonus widens an unbounded std past the clip (docs/benchmarks.md at 458baab, "Does PPO
    learn on Nav1-Point?")."""
    action_squash: str = "clip"
    """How the actor's Gaussian sample becomes the world's action: ``clip`` (the world clips it
    to [-1, 1]; the paper's form) or ``tanh`` (a squashed Gaussian, a = tanh(u), whose entropy
    bonus is the squashed action's and so bounded). Not in the paper (docs/agent.md,
    "Navigation: options trained with PPO")."""
    entropy_std_cap: float | None = None
    """The entropy bonus counts each action dimension's std only up to this (None, ``none`` at
    the command line: the whole Gaussian's entropy, the paper's; clipped actions only; the
    Navigation presets set 1.0). Past the cap the bonus stops widening the std, which with a
    linear mean and clipped actions it otherwise does without end, the mean growing with it
    (docs/agent.md, "Navigation: options trained with PPO"). Not in the paper."""
    actor_mean: str = "linear"
    """The actor's mean: ``linear`` (a linear layer on the Tanh head) or ``tanh`` (that layer
    through a Tanh, so the mean stays in the action box, as DeepLTL's actor). With a linear
    mean and clipped actions, mean and std can grow together without changing what the world
    gets, and the entropy bonus drives them there (docs/agent.md, "Navigation: options trained
    with PPO")."""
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
    boundary where eq. 4 reads it. The ``nav1-point`` preset sets it (docs/agent.md,
    "v_target lambda")."""
    rings_raw: bool = False
    """With ``goal_planes`` on a continuous world: the lidar rings' columns pass the observation
    normaliser unchanged (their values lie in [0, 1]) instead of being standardised with the
    rest. Not in the paper; off: on the fast loop the normalised rings aimed better on two seeds
    of three (docs/benchmarks.md, "Do the Navigation options head for their subgoal?")."""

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
            "action_squash": (c.action_squash in SQUASHES, _one_of(SQUASHES)),
            "actor_mean": (c.actor_mean in ACTOR_MEANS, _one_of(ACTOR_MEANS)),
            "entropy_std_cap": (
                c.entropy_std_cap is None or (c.entropy_std_cap > 0 and c.action_squash == "clip"),
                "> 0 with action_squash='clip', or none (a tanh-squashed Gaussian's entropy "
                "is bounded already)",
            ),
            "v_target": (c.v_target in V_TARGETS, _one_of(V_TARGETS)),
            "perception_hidden": widths_check(c.perception_hidden),
        }


DQN_FIELDS = tuple(f.name for f in dataclasses.fields(DQNConfig))
"""The settings of the ``dqn`` section (the grid worlds' DQN learners)."""
PPO_FIELDS = tuple(f.name for f in dataclasses.fields(PPOConfig))
"""The settings of the ``ppo`` section (the continuous worlds' PPO learners)."""
SECTIONS = {"dqn": DQNConfig, "ppo": PPOConfig}


__all__ = ["DQN_FIELDS", "PPO_FIELDS", "SECTIONS", "DQNConfig", "PPOConfig"]
