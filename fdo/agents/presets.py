"""Training presets, one per world: the paper's tables (Table 2 for the grids, Table 1 for
Navigation) plus this project's budgets and named departures; ``fdo train --env NAME`` starts
from one, and every field can be overridden."""

from __future__ import annotations

from fdo.agents.config import FORMULA_METHODS, TrainConfig

# Table 1's PPO values (Navigation, A.5 / A.8 / A.10) and the departures every Navigation preset
# makes: 64 worlds (the paper gives none; docs/benchmarks.md, "How fast does PPO train on
# Navigation?"), so a rollout of 2048 env steps is 32 steps of each world, and ppo_epochs keeps
# its default (the paper gives no epoch count); two goal rings (docs/methods/options-ppo.md,
# "Goal rings"); an evaluation every 500k steps, not 100k (a navigation episode runs up to 1000
# steps); and an entropy bonus that counts each action dimension's std only up to 1, the box's
# half-width (docs/methods/options-ppo.md, "Departures from the paper": `entropy_std_cap`).
_NAVIGATION = dict(
    num_envs=64, total_steps=15_000_000, eval_every=500_000, eval_episodes=50,  # the run
    ppo_steps=2048, ppo_minibatch=256, lr=3e-4, grad_clip=0.5, clip_eps=0.2,  # the PPO update
    gamma=0.995, gae_lambda=0.95, ent_coef=0.01, vf_coef=0.5, entropy_std_cap=1.0,  # its loss
    reward_final=10.0, her_ratio=1.0, goal_planes=2,  # the options
)  # fmt: skip

_ROOM = dict(total_steps=3_000_000, q_update_every=5, v_update_every=5,
             target_update_every=1500, her_ratio=1.0, lr=2e-4)  # fmt: skip

TRAIN_PRESETS: dict[str, dict] = {
    # Table 2's Letter values (the defaults) and this project's budget (held to its targets)
    "letter": dict(env="letter", total_steps=2_000_000),
    "letterworld": dict(env="letterworld", total_steps=2_000_000),
    # Table 2's Room values and this project's budget; Room seen from the agent
    # (fdo/RoomEgo-v0): the same values, another observation
    **{name: dict(env=name, **_ROOM) for name in ("room", "room-ego")},
    # The long-horizon Letter maps of A.6 (8 letters, each twice; n x n tori): Letter's values,
    # the paper's 10M steps (Figure 9 evaluates at 3M, 5M and 10M) and A.6's task family.
    **{
        name: dict(env=name, total_steps=10_000_000, eval_tasks=("long:4", "long:6", "long:8"))
        for name in ("letter10", "letter15", "letter20")
    },
    # DeepLTL's FlatWorld (Discrete(9) moves of a point among overlapping circles): Table 2's
    # DQN values with a wider MLP for the position, double Q-learning, epsilon's decay over the
    # first 10% of the steps, half the default failure reward, and this project's budget (at
    # most 5M steps; DeepLTL trains 15M). Why each: docs/envs.md, "FlatWorld".
    "flatworld": dict(
        env="flatworld",
        total_steps=2_500_000,
        hidden=(256, 256),
        double_q=True,
        eps_fraction=0.1,
        fail_reward=-0.5,
    ),  # fmt: skip
    # Navigation's four worlds, trained with PPO. Nav1-Point's V regresses to the on-policy
    # TD(lambda) return of the whole remaining sequence, not eq. 2 (not in the paper; the other
    # worlds keep eq. 2: docs/methods/options-ppo.md, "v_target lambda").
    "nav1-point": dict(env="nav1-point", **_NAVIGATION, v_target="lambda"),
    "nav2-point": dict(env="nav2-point", **_NAVIGATION),
    "nav1-car": dict(env="nav1-car", **_NAVIGATION),
    "nav2-car": dict(env="nav2-car", **_NAVIGATION),
    # DeepLTL's PointLtl2 world (4 colours, radius 0.4, a boundary) and LTL2Action's ZoneEnv, with
    # the same PPO; their tasks are LTL (docs/nav.md).
    "pointltl2": dict(env="pointltl2", **_NAVIGATION),
    "zones": dict(env="zones", **_NAVIGATION),
}


USER_ENV_PRESET: dict = dict(total_steps=2_000_000)
"""Your own Gymnasium env (``module:Id``, docs/envs.md "Your own world") with Discrete actions:
Letter's preset, that is Table 2's DQN values and Letter's budget, with no goal planes (its
vector observations are read by an MLP, `fdo.nets.perception.VectorMLP`).
``preset("module:Id")`` starts from it."""

USER_BOX_PRESET: dict = {
    **{k: v for k, v in _NAVIGATION.items() if k != "goal_planes"},
    "num_envs": 16,
    "total_steps": 1_000_000,
    "eval_every": 100_000,
}
"""Your own env with Box actions: Navigation's PPO values (Table 1) without goal rings, 16
worlds (a Gymnasium env steps in Python, one at a time) and a budget of 1M steps."""


def user_preset(env: str) -> dict:
    """The preset of your own env ``env``: `USER_BOX_PRESET` for Box actions, else
    `USER_ENV_PRESET`."""
    from fdo.envs.registry import action_kind

    return USER_BOX_PRESET if action_kind(env) == "box" else USER_ENV_PRESET


def is_user_preset(name) -> bool:
    """Whether ``name`` is your own Gymnasium env (`USER_ENV_PRESET`), not a preset."""
    from fdo.envs.registry import is_user_env

    try:
        return isinstance(name, str) and name not in TRAIN_PRESETS and is_user_env(name)
    except ValueError:
        return False


def preset(name: str, **overrides) -> TrainConfig:
    if is_user_preset(name):
        return TrainConfig(**{**user_preset(name), "env": name, **overrides})
    if name not in TRAIN_PRESETS:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(sorted(TRAIN_PRESETS))}")
    values = dict(TRAIN_PRESETS[name])
    if overrides.get("method") in FORMULA_METHODS and "goal_planes" not in overrides:
        values.pop("goal_planes", None)  # a world's goal inputs are the options' own
    if overrides.get("action_squash") == "tanh" and "entropy_std_cap" not in overrides:
        values.pop("entropy_std_cap", None)  # a squashed Gaussian's bonus is bounded already
    values.update(overrides)
    return TrainConfig(**values)


__all__ = [
    "TRAIN_PRESETS",
    "USER_BOX_PRESET",
    "USER_ENV_PRESET",
    "is_user_preset",
    "preset",
    "user_preset",
]
