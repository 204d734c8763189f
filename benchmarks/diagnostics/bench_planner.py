"""Zero-shot results of a checkpoint, the myopia scenario, and the unsafe-mask calibration.

    .venv/bin/python benchmarks/diagnostics/bench_planner.py --checkpoint checkpoints/letter.pt \\
        --episodes 500

1. ``fdo eval`` on unseen DNF and Recursive tasks (fixed seed), success / return / optimality.
2. The paper's Figure 2 (Letter) or Figure 1 (Room) scenario, letters mapped onto a, b, c:
   agent steps against the optimum and the myopic path.
3. kappa: on random layouts, how well ``Q_q(s, a; empty) >= kappa`` predicts that action a
   enters letter q (precision and recall against the world's own transition table).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from fdo.agents import load_agent
from fdo.envs import Layout, make_batch, resolve_env_id
from fdo.envs.grid.oracle import myopic_steps, optimal_steps
from fdo.envs.grid.scenarios import SCENARIOS
from fdo.evaluate import evaluate, summarize
from fdo.evaluate import zero_shot as zero_shot_module
from fdo.evaluate.zero_shot import eval_settings, make_policy, run_episodes, write_records
from fdo.logic import parse
from fdo.planner import OptionPlanner, PlannerConfig
from fdo.planner.safety import calibrate_kappa


class HorizonPlanner(OptionPlanner):
    """The MPC planner with each option conditioned on only the first ``future_horizon``
    subgoals after its own (0: the options run myopically) while V still ranks whole sequences:
    a probe of how much the options use their future (docs/benchmarks.md)."""

    def __init__(self, agent, config: PlannerConfig | None = None, future_horizon: int = 0):
        if future_horizon < 0:
            raise ValueError(f"future_horizon must be >= 0, got {future_horizon}")
        super().__init__(agent, config)
        self.future_horizon = future_horizon

    def option_sequence(self, plan):
        return plan[: 1 + self.future_horizon]


def policy(agent, planner: PlannerConfig | None, future_horizon: int | None):
    if future_horizon is None:
        return make_policy(agent, planner)
    return HorizonPlanner(agent, planner, future_horizon)


def zero_shot(
    agent,
    env_id: str,
    episodes: int,
    seed: int,
    out: Path | None,
    planner: PlannerConfig | None = None,
    future_horizon: int | None = None,
    checkpoint: Path | None = None,
) -> None:
    for family in ("dnf", "recursive"):
        t = time.perf_counter()
        if future_horizon is None:
            records = evaluate(agent, env_id, family, episodes, seed, planner=planner)
        else:
            original = zero_shot_module.make_policy
            zero_shot_module.make_policy = lambda a, p=None: HorizonPlanner(a, p, future_horizon)
            try:
                records = evaluate(agent, env_id, family, episodes, seed, planner=planner)
            finally:
                zero_shot_module.make_policy = original
        s = summarize(records)
        print(
            f"{family:9s} n={s.episodes} success {s.success[0]:.3f}±{s.success[1]:.3f}  "
            f"return {s.episode_return[0]:.3f}±{s.episode_return[1]:.3f}  "
            f"optimality {s.optimality[0]:.3f}±{s.optimality[1]:.3f}  "
            f"steps {s.steps[0]:.1f}  ({time.perf_counter() - t:.0f} s)"
        )
        if out:
            out.mkdir(parents=True, exist_ok=True)
            settings = eval_settings(agent, checkpoint, env_id, family, episodes, seed, planner)
            if future_horizon is not None:
                settings["future_horizon"] = future_horizon
            write_records(out / f"{family}.json", settings, records)


def scenario_variants(layout: Layout) -> list[Layout]:
    """The Letter scenario under every symmetry of the torus (8 rotations / reflections x all
    translations): the same distances, so the same optimum, but different pictures, which
    averages out a critic's small errors (392 variants on 7x7)."""
    letters = layout.letter_array()
    n = letters.shape[0]
    agent = np.zeros_like(letters, dtype=bool)
    agent[layout.agent] = True
    out = []
    for k in range(4):
        for flip in (False, True):
            lt, ag = np.rot90(letters, k), np.rot90(agent, k)
            if flip:
                lt, ag = lt[:, ::-1], ag[:, ::-1]
            for dr in range(n):
                for dc in range(n):
                    lt2 = np.roll(lt, (dr, dc), axis=(0, 1))
                    pos = np.argwhere(np.roll(ag, (dr, dc), axis=(0, 1)))[0]
                    out.append(Layout.from_arrays(lt2, (int(pos[0]), int(pos[1]))))
    return out


def scenario(
    agent, env_id: str, planner: PlannerConfig | None = None, future_horizon: int | None = None
) -> None:
    name = "figure1" if "Room" in env_id else "figure2"
    sc = SCENARIOS[name]
    letters = agent.space.propositions
    mapping = dict(zip(sc.world_kwargs["propositions"], letters))
    task = sc.task
    for old, new in sorted(mapping.items(), key=lambda kv: -len(kv[0])):
        task = task.replace(old, new)
    layouts = [sc.layout] if "Room" in env_id else scenario_variants(sc.layout)
    tasks = [parse(task)] * len(layouts)
    steps, success, history = run_episodes(
        agent, env_id, layouts, tasks, policy(agent, planner, future_horizon)
    )
    plans = " | ".join(" -> ".join(map(str, p.sequence)) for p in history[0])
    optimal = float(np.mean(success & (steps == sc.optimal_steps)))
    print(
        f"{name} ({task}), {len(layouts)} symmetric variants: success {success.mean():.3f}, "
        f"mean steps {steps[success].mean():.2f} (optimal {sc.optimal_steps}, myopic "
        f"{sc.myopic_steps}), optimal path taken in {optimal:.3f}; first variant plans {plans}"
    )


def myopic_traps(
    agent,
    env_id: str,
    episodes: int = 300,
    seed: int = 11,
    planner: PlannerConfig | None = None,
    future_horizon: int | None = None,
) -> None:
    """In-distribution myopia test: random layouts and tasks ``x ; y ; z`` (distinct letters) on
    which reaching each subgoal by its own shortest path (the myopic plan) is strictly longer
    than the optimum. Reports the agent's mean steps against both, and how often it does better
    than the myopic plan."""
    rng = np.random.default_rng(seed)
    world = make_batch(env_id, 1)
    layouts, tasks, opt, myo = [], [], [], []
    while len(layouts) < episodes:
        world.reset(seed=int(rng.integers(2**31 - 1)))
        letters = rng.choice(agent.space.propositions, size=3, replace=False)
        model = world.tabular(0)
        o = optimal_steps(model, " ; ".join(letters), world.max_episode_steps).steps
        m = myopic_steps(model, list(letters), world.max_episode_steps)
        if o is not None and m is not None and m > o:
            layouts.append(world.get_layout(0))
            tasks.append(parse(" ; ".join(letters)))
            opt.append(o)
            myo.append(m)
    steps, success, _ = run_episodes(
        agent, env_id, layouts, tasks, policy(agent, planner, future_horizon)
    )
    opt, myo = np.array(opt), np.array(myo)
    ok = success
    print(
        f"myopic traps ({episodes} layouts where the myopic plan is longer): success "
        f"{ok.mean():.3f}; mean steps {steps[ok].mean():.2f} vs optimal {opt[ok].mean():.2f} and "
        f"myopic {myo[ok].mean():.2f}; "
        f"beat the myopic plan in {(ok & (steps < myo)).mean():.3f}, "
        f"optimal in {(ok & (steps == opt)).mean():.3f}"
    )


@torch.no_grad()
def kappa_accuracy(agent, env_id: str, layouts: int = 30, seed: int = 7) -> None:
    kappa = OptionPlanner(agent).kappa
    world = make_batch(env_id, layouts)
    world.reset(seed=seed)
    tp = fp = fn = 0
    for b in range(layouts):
        model = world.tabular(b)
        states = np.unique(model.next_state[model.start])  # a few reachable states
        frontier = set(states.tolist())
        for _ in range(8):
            frontier |= set(model.next_state[list(frontier)].ravel().tolist())
        states = np.array(sorted(s for s in frontier if model.label[s] < 0))
        obs = model.observe(states)
        for q in range(agent.space.k):
            seq = np.full((len(states), 2), agent.space.pad)
            seq[:, 0] = q
            pred = agent.q_values(obs, seq).numpy() >= kappa
            truth = model.label[model.next_state[states]] == q
            tp += int((pred & truth).sum())
            fp += int((pred & ~truth).sum())
            fn += int((~pred & truth).sum())
    print(
        f"kappa {kappa:.4f}: precision {tp / max(1, tp + fp):.3f}, "
        f"recall {tp / max(1, tp + fn):.3f} "
        f"({tp + fn} unsafe (state, action) pairs on {layouts} layouts)"
    )


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--checkpoint", type=Path, required=True)
    p.add_argument("--episodes", type=int, default=500)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--json-dir", type=Path, default=None)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--future-horizon", type=int, default=None, help="options see h subgoals ahead")
    p.add_argument("--score", default=None, help="what ranks sequences: v, q or mean")
    p.add_argument("--symmetric", action="store_true", help="average critics over 8 views")
    p.add_argument(
        "--paper-planner",
        action="store_true",
        help="ignore the planner settings stored with the agent (PlannerConfig defaults)",
    )
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    agent = load_agent(a.checkpoint)
    env_id = resolve_env_id(agent.config.env)
    if getattr(agent, "kappa", 0.0) is None:  # trained before kappa was stored: fit it now
        agent.kappa = calibrate_kappa(agent, env_id)[0]
    print(f"kappa in use: {getattr(agent, 'kappa', None)}")
    print(f"{a.checkpoint}: {agent.config.method} on {env_id}")
    given = {}
    if a.score is not None:
        given["score"] = a.score
    if a.symmetric:
        given["symmetric"] = True
    planner = PlannerConfig(**given) if a.paper_planner else PlannerConfig.for_agent(agent, **given)
    print(f"planner: {planner.describe()}")
    h = a.future_horizon
    zero_shot(agent, env_id, a.episodes, a.seed, a.json_dir, planner, h, a.checkpoint)
    scenario(agent, env_id, planner, h)
    if "Room" not in env_id:
        myopic_traps(agent, env_id, planner=planner, future_horizon=h)
    kappa_accuracy(agent, env_id)


if __name__ == "__main__":
    import sys

    sys.path.insert(1, str(Path(__file__).resolve().parents[1]))  # benchmarks/: _cli
    from _cli import run

    run(main)
