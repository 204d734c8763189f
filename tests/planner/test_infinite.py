"""Tasks that never end, end to end on a grid: the task env's visits, the oracle's exact
maximum against brute force, and the planner's patrol against that maximum."""

from itertools import product

import numpy as np
import pytest

from fdo.agents import load_agent
from fdo.envs import make_batch, make_task_env
from fdo.envs.grid.oracle import optimal_visits
from fdo.evaluate.zero_shot import evaluate, summarize
from fdo.logic import advance, parse_task

LETTER = "checkpoints/letter.pt"

pytest.importorskip("spot")

TASK = "ltl:GF a & GF b & G !c"


def test_the_task_env_counts_visits_and_never_ends_on_success():
    env = make_task_env("letter", task=TASK, max_episode_steps=60)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    task, visits, rewards = parse_task(TASK, env.unwrapped.propositions), 0, 0.0
    for t in range(60):
        _, reward, terminated, truncated, info = env.step(int(rng.integers(4)))
        task, visit = advance(task, info["propositions"])
        visits += visit
        rewards += reward
        assert info["accepting_visit"] == visit and info["visits"] == visits
        if terminated:  # only a violation (c) ends it
            assert "c" in info["propositions"]
            break
        assert truncated == (t == 59)
    assert rewards == pytest.approx(-0.01 * (t + 1) + visits)


def test_the_exact_maximum_of_visits_is_brute_force_on_short_horizons():
    world = make_batch("letter", 1)
    for seed in range(3):
        world.reset(seed=seed)
        model = world.tabular(0)
        task = parse_task("ltl:GF a & GF b", model.propositions)
        for horizon in (3, 5):
            best = 0
            for actions in product(range(4), repeat=horizon):
                s, q, n = model.start, task, 0
                for a in actions:
                    s = int(model.next_state[s, a])
                    q, visit = advance(q, model.symbols(s))
                    n += visit
                best = max(best, n)
            assert optimal_visits(model, task, horizon) == best


def test_the_planner_patrols_near_the_exact_maximum():
    agent = load_agent(LETTER)
    records = evaluate(agent, "fdo/Letter-v0", "ltl:GF a & GF b", episodes=8, seed=5, batch=8)
    s = summarize(records)
    assert s.infinite and s.violation[0] == 0.0
    assert all(r.steps == 75 and r.visits <= r.max_visits for r in records)
    assert s.optimality[0] >= 0.6, [(r.visits, r.max_visits) for r in records]
