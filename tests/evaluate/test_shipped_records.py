"""Every shipped agent gives the records it gave when they were written (tests/data/
shipped-records.json: a few episodes each, evaluation seed 1001, the planner it ships with), so a
change to the code around the agents cannot change what they do unnoticed. Grids are exact;
a Navigation episode (continuous physics over hundreds of steps, float arithmetic that may differ
between CPUs) must keep its success and its steps within 10%."""

import json
from pathlib import Path

import pytest
import torch

from fdo.agents import load_agent
from fdo.envs import resolve_env_id
from fdo.evaluate.zero_shot import evaluate
from fdo.planner import PlannerConfig

ROOT = Path(__file__).resolve().parents[2]
RECORDS = json.loads((ROOT / "tests" / "data" / "shipped-records.json").read_text())
TASKS = {
    "letter": "dnf",
    "room": "dnf",
    "letterworld": "deepltl-letter",
    "nav1-point": "dnf",
    "nav2-point": "dnf",
    "nav1-car": "dnf",
    "pointltl2": "deepltl-zones",
}
GRIDS = ("letter", "room", "letterworld")


@pytest.mark.parametrize("name", list(TASKS))
def test_a_shipped_agent_gives_its_recorded_episodes(name):
    torch.set_num_threads(1)
    agent = load_agent(ROOT / "checkpoints" / f"{name}.pt")
    stored = getattr(agent, "planner", None)
    planner = PlannerConfig.from_dict(stored) if stored else PlannerConfig()
    expected = RECORDS[name]
    records = evaluate(
        agent, resolve_env_id(agent.config.env), TASKS[name], len(expected), 1001, planner=planner
    )
    got = [[r.task, r.success, r.steps, round(r.episode_return, 6)] for r in records]
    if name in GRIDS:
        assert got == expected
        return
    for (task, success, steps, _), (task0, success0, steps0, _) in zip(got, expected):
        assert (task, success) == (task0, success0)
        assert abs(steps - steps0) <= 0.1 * steps0, (task, steps, steps0)
