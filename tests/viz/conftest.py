"""Tiny untrained agents and fixed layouts for the Figure 10 tests (heat maps and their driver)."""

import pytest
import torch

from fdo.agents import DQNAgent, preset
from fdo.envs import Layout, make_batch

LETTER_PICTURE = [
    "a.....b",
    ".......",
    "...@...",
    ".......",
    ".......",
    ".......",
    "a.c...d",
]
ROOM_PICTURE = [  # the bottom-left room has no door; the bottom-right one is behind the lock
    "#########",
    "#@..#..b#",
    "#.......#",
    "#a$.#...#",
    "######G##",
    "#...#...#",
    "#...#.c.#",
    "#...#...#",
    "#########",
]


def make_tiny_agent(env: str, seed: int = 0) -> DQNAgent:
    torch.manual_seed(seed)
    config = preset("letter", env=env, gcn_steps=1, hidden=(16,))
    world = make_batch(env, 1)
    return DQNAgent(config, world.observation_shape, world.n_actions, world.propositions)


def make_world_on(env: str, picture: list[str]):
    world = make_batch(env, 1)
    world.reset(layouts=[Layout.from_text(picture, world.propositions)])
    return world


@pytest.fixture
def tiny_agent():
    """``tiny_agent(env, seed=0)``: an untrained FDO agent for the world ``env``."""
    return make_tiny_agent


@pytest.fixture
def room_picture():
    return list(ROOM_PICTURE)


@pytest.fixture
def letter_world():
    return make_world_on("letter", LETTER_PICTURE)


@pytest.fixture
def room_world(room_picture):
    return make_world_on("room", room_picture)
