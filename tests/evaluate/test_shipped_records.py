"""Every shipped agent gives the records it gave when they were written (tests/data/
shipped-records.json, evaluation seed 1001, the planner it ships with), so that a change to the
code around the agents cannot change what they do unnoticed, on any CPU.

* Grids: a few episodes, exact (greedy Q over a discrete world: a last-bit difference between
  CPUs moves no argmax the records meet).
* Navigation: a MuJoCo rollout steered by a network and a shield for hundreds of steps is
  chaotic; a last-bit difference in a matrix product (another CPU's SIMD width or BLAS kernel)
  grows into another path within 15-50 steps (measured with ``ATEN_CPU_CAPABILITY=default
  MKL_CBWR=COMPATIBLE OPENBLAS_CORETYPE=Prescott``: one episode of PointLtl2 took 271 steps on
  one code path, 394 on the other). So what is compared is what holds everywhere: at the first
  state of each episode (before any physics), the plan the planner picks, its value and the
  option's mean action, to 1e-4; over 16 episodes, the successes (at most one fewer) and the
  mean steps (within 15%).

Regenerate after a deliberate change: ``python tests/evaluate/test_shipped_records.py --write``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from fdo.agents import load_agent
from fdo.envs import make_batch, resolve_env_id
from fdo.evaluate.zero_shot import (
    draw_episode,
    episode_seed,
    evaluate,
    make_policy,
    propositions_of,
    task_sampler,
)
from fdo.logic import decompose
from fdo.nets.rows import padded
from fdo.planner import PlannerConfig
from fdo.planner.mpc import undominated

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "shipped-records.json"
TASKS = {
    "letter": "dnf",
    "room": "dnf",
    "letterworld": "deepltl-letter",
    "nav1-point": "dnf",
    "nav2-point": "dnf",
    "nav1-car": "dnf",
    "pointltl2": "deepltl-zones",
}
GRIDS = {"letter": 5, "room": 3, "letterworld": 5}
NAV_EPISODES, NAV_STARTS = 16, 4
"""Navigation: episodes whose successes and mean steps are compared; of them, the first whose
first state is compared."""
SEED = 1001


def _agent(name: str):
    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / f"{name}.pt")
    stored = getattr(agent, "planner", None)
    return agent, PlannerConfig.from_dict(stored) if stored else PlannerConfig()


def _episodes(name: str, n: int) -> list[list]:
    agent, planner = _agent(name)
    env_id = resolve_env_id(agent.config.env)
    records = evaluate(agent, env_id, TASKS[name], n, SEED, planner=planner)
    return [[r.task, r.success, r.steps, round(r.episode_return, 6)] for r in records]


def _first_states(name: str, n: int) -> list[dict]:
    """At the first state of episodes 0..n-1: every candidate plan's value, the plan taken and
    the running option's mean action (the planner's own calls, rows as alone)."""
    agent, config = _agent(name)
    env_id = resolve_env_id(agent.config.env)
    sample = task_sampler(TASKS[name], propositions_of(agent), env_id)
    out = []
    for i in range(n):
        layout, formula, _ = draw_episode(env_id, episode_seed(SEED, i), sample)
        world = make_batch(env_id, 1)
        obs = world.reset(layouts=[layout])
        world.close()
        planner = make_policy(agent, config, env_id)
        planner.reset([formula], [episode_seed(SEED, i)])
        cands = undominated([tuple(s) for s in decompose(formula) if s])
        values = planner._values(np.repeat(obs, len(cands), 0), planner._encode(cands))
        planner.act(obs)
        plan = planner.plans[0]
        seq = planner._encode([planner.option_sequence(plan)])
        mean, std = padded(lambda o, q: agent.distribution(agent.features(o), q), obs, seq)
        out.append(
            {
                "task": str(formula),
                "plan": [str(lit) for lit in plan],
                "values": sorted((float(v) for v in values), reverse=True),
                "mean": mean[0].tolist(),
                "std": std[0].tolist(),
            }
        )
    return out


def record(name: str) -> dict | list:
    if name in GRIDS:
        return _episodes(name, GRIDS[name])
    episodes = _episodes(name, NAV_EPISODES)
    return {
        "episodes": episodes,
        "successes": sum(e[1] for e in episodes),
        "mean_steps": float(np.mean([e[2] for e in episodes])),
        "first_states": _first_states(name, NAV_STARTS),
    }


RECORDS = json.loads(DATA.read_text())


@pytest.mark.parametrize("name", list(GRIDS))
def test_a_shipped_grid_agent_gives_its_recorded_episodes(name):
    assert _episodes(name, GRIDS[name]) == RECORDS[name]


@pytest.mark.parametrize("name", [n for n in TASKS if n not in GRIDS])
def test_a_shipped_navigation_agent_starts_as_recorded(name):
    """Before any physics the computation is short: the same plans, values and actions to
    1e-4 on any CPU. A plan is compared where the recorded best leads the next by over 1e-3."""
    expected = RECORDS[name]["first_states"]
    for got, want in zip(_first_states(name, NAV_STARTS), expected, strict=True):
        assert got["task"] == want["task"]
        assert np.allclose(got["values"], want["values"], atol=1e-4), (got, want)
        values = want["values"]
        if len(values) == 1 or values[0] - values[1] > 1e-3:
            assert got["plan"] == want["plan"], (got, want)
            assert np.allclose(got["mean"], want["mean"], atol=1e-4), (got, want)
            assert np.allclose(got["std"], want["std"], atol=1e-4), (got, want)


@pytest.mark.parametrize("name", [n for n in TASKS if n not in GRIDS])
def test_a_shipped_navigation_agent_scores_as_recorded(name):
    """Over 16 episodes (chaotic each, so compared as a whole): the same tasks, at most one
    success fewer, mean steps within 15% of the record."""
    expected = RECORDS[name]
    got = _episodes(name, NAV_EPISODES)
    assert [e[0] for e in got] == [e[0] for e in expected["episodes"]]
    assert sum(e[1] for e in got) >= expected["successes"] - 1, got
    mean = float(np.mean([e[2] for e in got]))
    assert abs(mean - expected["mean_steps"]) <= 0.15 * expected["mean_steps"], (mean, expected)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/evaluate/test_shipped_records.py --write")
    DATA.write_text(json.dumps({name: record(name) for name in TASKS}, indent=1) + "\n")
    print(f"wrote {DATA}")
