"""Training presets, one per world: the paper's tables (Table 2 for the grids, Table 1 for
Navigation) plus this project's budgets and named departures; ``fdo train --env NAME`` starts
from one, and every field can be overridden."""

from __future__ import annotations

from fdo.agents.config import FORMULA_METHODS, TrainConfig

# Per-world values of Table 2, plus this project's budgets (2M / 3M steps, held to its targets).
TRAIN_PRESETS: dict[str, dict] = {
    "letter": dict(env="letter", total_steps=2_000_000),
    "letterworld": dict(env="letterworld", total_steps=2_000_000),
    "room": dict(
        env="room",
        total_steps=3_000_000,
        q_update_every=5,
        v_update_every=5,
        target_update_every=1500,
        her_ratio=1.0,
        lr=2e-4,
    ),
}
# Room seen from the agent (fdo/RoomEgo-v0): the Room values of Table 2, another observation.
TRAIN_PRESETS["room-ego"] = {**TRAIN_PRESETS["room"], "env": "room-ego"}
# The long-horizon Letter maps of A.6 (8 letters, each twice; n x n tori): Letter's Table 2
# values, the paper's 10M steps (Figure 9 evaluates at 3M, 5M and 10M) and A.6's task family.
for _n in (10, 15, 20):
    TRAIN_PRESETS[f"letter{_n}"] = dict(
        env=f"letter{_n}", total_steps=10_000_000, eval_tasks=("long:4", "long:6", "long:8")
    )

# Navigation (A.5, A.8) trains with PPO: Table 1's values. The paper gives no epoch count
# (ppo_epochs) or number of parallel worlds: 64 worlds step fastest (docs/benchmarks.md), and
# make a rollout of 2048 env steps 32 steps of each world.
for _name in ("nav1-point", "nav2-point", "nav1-car", "nav2-car"):
    TRAIN_PRESETS[_name] = dict(
        env=_name,
        num_envs=64,
        total_steps=15_000_000,
        ppo_steps=2048,
        ppo_minibatch=256,
        gamma=0.995,
        reward_final=10.0,
        her_ratio=1.0,
        lr=3e-4,
        gae_lambda=0.95,
        ent_coef=0.01,
        vf_coef=0.5,
        grad_clip=0.5,
        clip_eps=0.2,
        # the subgoals' lidar rings as inputs shared by all subgoals (not in the paper: with the
        # one-hot alone the trained actors ignore their subgoal; docs/agent.md, "Goal rings")
        goal_planes=2,
        # a navigation evaluation runs up to 1000 steps an episode: every 500k steps, not 100k
        eval_every=500_000,
        eval_episodes=50,
    )

# DeepLTL's PointLtl2 world (4 colours, radius 0.4, a boundary) and LTL2Action's ZoneEnv, learnt
# with the same Table 1 PPO; their tasks are LTL (docs/nav.md).
TRAIN_PRESETS["pointltl2"] = {**TRAIN_PRESETS["nav1-point"], "env": "pointltl2"}
TRAIN_PRESETS["zones"] = {**TRAIN_PRESETS["nav1-point"], "env": "zones"}
# The Navigation worlds' entropy bonus counts each action dimension's std only up to 1, the
# box's half-width (not in the paper: uncapped, the bonus widens the std past the clip without
# end, 9.8 nats at 6M, and the options slow after 2-4M; with the cap every Point fast-loop seed
# aims by 500k, PointLtl2's options are faster at 3M and Nav1-Car's reach a zone in 2.99x the
# bound at 5M against 4.02 uncapped; docs/agent.md, "Navigation: options trained with PPO").
for _name in ("nav1-point", "nav2-point", "pointltl2", "zones", "nav1-car", "nav2-car"):
    TRAIN_PRESETS[_name]["entropy_std_cap"] = 1.0

# Nav1-Point's V learns the on-policy TD(lambda) return of the whole remaining sequence instead
# of eq. 2's max of Monte Carlo returns (not in the paper: two seeds at 5M +0.044 / +0.041
# bound-over-steps over eq. 2, now level with No-value; behind eq. 2 on Nav2-Point (0.016, DNF),
# Nav1-Car and PointLtl2, so those keep eq. 2; docs/agent.md, "v_target lambda").
TRAIN_PRESETS["nav1-point"]["v_target"] = "lambda"


def preset(name: str, **overrides) -> TrainConfig:
    if name not in TRAIN_PRESETS:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(sorted(TRAIN_PRESETS))}")
    values = dict(TRAIN_PRESETS[name])
    if overrides.get("method") in FORMULA_METHODS and "goal_planes" not in overrides:
        values.pop("goal_planes", None)  # a world's goal inputs are the options' own
    if overrides.get("action_squash") == "tanh" and "entropy_std_cap" not in overrides:
        values.pop("entropy_std_cap", None)  # a squashed Gaussian's bonus is bounded already
    values.update(overrides)
    return TrainConfig(**values)


__all__ = ["TRAIN_PRESETS", "preset"]
