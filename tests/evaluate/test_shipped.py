"""The checkpoints the README runs load with this code and still solve unseen tasks as well as
they did: success and mean optimality (agent steps against the exact optimum) on fixed episodes.

How many episodes. The test is deterministic (a fixed evaluation seed gives the same layouts and
tasks), so it can only fail when the agent or the code executing it changed. It should then fail
for a drop of 0.05 in mean optimality. Each threshold sits a little (delta, about 0.02) below
the value measured here, so a drop of 0.05 shows as a measured drop of 0.05 give or take
sd / sqrt(N), sd being the spread of per-episode optimality, and is caught when
(0.05 - delta) / (sd / sqrt(N)) is large:

  Letter  sd 0.05 (DNF) / 0.08-0.10 (Recursive), N = 200: SE 0.004 / 0.006, caught at z > 5;
          a Letter episode costs about 6 ms, so 200 of each cost about 2 s.
  Room    sd 0.11 (DNF, 400 episodes of seed 7) / 0.16-0.19 (Recursive), with the shipped
          planner (symmetric critics, ranked by Q), an episode costs 0.5 s (DNF) and 1.1 s
          (Recursive) of one core: N = 30 and 20 fit the ~40 s this file may take. DNF: SE 0.021,
          z = 1.3 (caught 9 times in 10); Recursive: SE 0.04, a drop of 0.05 is caught 2 times in
          3 and one of 0.1 19 times in 20 (its spread is mostly the rare failed episode).

  LetterWorld  DeepLTL's five tasks drawn uniformly (``deepltl-letter``), sd 0.08, N = 100: SE
          0.008, z = 3.6; about 14 ms an episode.

Measured on evaluation seed 99 (1 torch thread): Letter DNF 200 episodes success 1.000,
optimality 0.989; Recursive 1.000 / 0.966. LetterWorld 100: 1.000 / 0.962. Room DNF 30: 1.000 /
0.993 (these 30 are easier than the 500-task mean, 0.950); Recursive 20: 1.000 / 0.932.
"""

from pathlib import Path

import pytest
import torch

from fdo.agents import load_agent
from fdo.envs import resolve_env_id
from fdo.evaluate import evaluate, summarize
from fdo.planner import PlannerConfig

ROOT = Path(__file__).resolve().parents[2]
SEED = 99

SHIPPED_PLANNER = {"letter": {}, "room": {"score": "q", "symmetric": True}, "letterworld": {}}
"""The planner settings each checkpoint is evaluated with in the README (and ships with)."""


@pytest.mark.parametrize(
    ("name", "tasks", "episodes", "success", "optimality"),
    [
        ("letter", "dnf", 200, 0.995, 0.97),  # measured 1.000 / 0.989
        ("letter", "recursive", 200, 0.995, 0.945),  # measured 1.000 / 0.966
        ("room", "dnf", 30, 0.96, 0.97),  # measured 1.000 / 0.993
        ("room", "recursive", 20, 0.95, 0.90),  # measured 1.000 / 0.932
        ("letterworld", "deepltl-letter", 100, 0.99, 0.94),  # measured 1.000 / 0.962
    ],
)
def test_shipped_checkpoint_solves_unseen_tasks(name, tasks, episodes, success, optimality):
    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / f"{name}.pt")
    assert agent.config.env.startswith(name)  # checkpoints are named after their world
    assert agent.kappa is not None  # calibrated when it was saved
    stored = getattr(agent, "planner", None)
    if stored is not None:  # the settings it ships with are the ones measured here
        assert PlannerConfig.from_dict(stored) == PlannerConfig(**SHIPPED_PLANNER[name])
    planner = PlannerConfig(**SHIPPED_PLANNER[name])
    env_id = resolve_env_id(agent.config.env)
    s = summarize(evaluate(agent, env_id, tasks, episodes=episodes, seed=SEED, planner=planner))
    assert s.episodes == episodes
    assert s.success[0] >= success, s
    assert s.optimality[0] >= optimality, s


def test_shipped_navigation_agent_solves_unseen_tasks():
    """checkpoints/nav1-point.pt (PPO options, the continuous planner with its shield) on 40 DNF
    episodes of seed 99: measured success 1.000, yardstick optimality 0.451, about 20 s. A
    continuous episode is costlier, hence fewer episodes and looser thresholds; optimality is the
    yardstick's lower bound over the steps (docs/benchmarks.md, "Navigation")."""
    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / "nav1-point.pt")
    assert agent.config.env == "nav1-point"
    s = summarize(evaluate(agent, resolve_env_id(agent.config.env), "dnf", 40, SEED))
    assert s.success[0] >= 0.95 and s.optimality[0] >= 0.38, s


def test_shipped_car_agent_solves_unseen_tasks():
    """checkpoints/nav1-car.pt (the Car robot, PPO options) on 30 DNF episodes of seed 99:
    measured success 1.000, yardstick optimality 0.248, about 20 s."""
    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / "nav1-car.pt")
    assert agent.config.env == "nav1-car"
    s = summarize(evaluate(agent, resolve_env_id(agent.config.env), "dnf", 30, SEED))
    assert s.success[0] >= 0.95 and s.optimality[0] >= 0.2, s


def test_shipped_flatworld_agent_solves_deepltls_tasks():
    """checkpoints/flatworld.pt (DQN options over FlatWorld's colours and their overlaps) on 40
    episodes of DeepLTL's five FlatWorld tasks drawn uniformly, seed 99. A learned critic on
    float positions may break a tie otherwise on another CPU, so the floor sits well below what
    was measured (success 0.95 on the development seed)."""
    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / "flatworld.pt")
    assert agent.assignments and agent.kappa is not None
    s = summarize(evaluate(agent, "fdo/FlatWorld-v0", "deepltl-flat", 40, SEED))
    assert s.success[0] >= 0.75 and s.optimality[0] >= 0.4, s


@pytest.mark.parametrize(
    "name, speed", [("nav1-point", 2.2), ("nav2-point", 2.2), ("pointltl2", 2.2), ("nav1-car", 3.6)]
)
def test_shipped_navigation_options_aim_at_their_subgoal(name, speed):
    """The goal-sensitivity probe (`fdo.evaluate.probe`) on 16 layouts per colour, about 5 s: the
    actor moves by over half a std between subgoals (the Point's turn; the Car steers by its
    wheels' difference, so one wheel), few one-zone episodes enter another colour first, and
    the option is not much slower than the go-to-zone controller (1.77-1.88x the bound on the
    Point worlds, 3.15x on Nav1-Car; the shipped agents read 1.64-1.88 and 3.08 here, the
    uncapped Car 4.07). The agents of A.9's nets failed this (turn shift 0.004 and 0.003 / std,
    another colour first in 67% and 75%, 4.3-6.6x the bound: docs/benchmarks.md, "Do the
    Navigation options head for their subgoal?")."""
    from fdo.evaluate.probe import goal_probe

    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / f"{name}.pt")
    r = goal_probe(agent, resolve_env_id(agent.config.env), worlds=16)
    shift = max(r.actor_shift) if name.endswith("car") else r.actor_shift[1]
    assert shift >= 0.5, r.table()
    assert r.other_first <= 0.25 and min(r.success.values()) >= 0.9, r.table()
    assert r.steps_over_bound <= speed, r.table()


def test_the_probe_acts_with_the_actors_mean_when_not_stochastic():
    """``stochastic=False``: every step's action is the actor's mean (zero noise), and the
    option still reaches its colour (DeepLTL's Zones evaluation acts with the mean too)."""
    from fdo.evaluate.probe import goal_probe

    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / "nav1-point.pt")
    noises, act = [], agent.act
    agent.act = lambda obs, seq, noise=None: (noises.append(noise), act(obs, seq, noise))[1]
    r = goal_probe(agent, resolve_env_id(agent.config.env), worlds=4, stochastic=False)
    assert noises and all(n is not None and not n.any() for n in noises)
    assert min(r.success.values()) >= 0.75, r.table()
