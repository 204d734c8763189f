"""Figure 10's computation and driver (`fdo.evaluate.fig10`): shapes, masks, agreement with
q_values, the exact optimum, the layout choice and ``fdo experiment fig10``, on tiny untrained
agents."""

import json

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from fdo.cli.main import app
from fdo.envs import make_batch
from fdo.evaluate.fig10 import cell_states, choose_layout, option_heatmaps
from fdo.logic import Literal
from fdo.viz.heatmap import parse_future

FUTURES = ["", "b", "b ; c"]


def test_letter_maps_have_the_grid_shape_and_match_q_values(tiny_agent, letter_world):
    agent = tiny_agent("letter")
    world = letter_world
    maps = option_heatmaps(agent, world, "a", FUTURES)
    assert maps.q.shape == (3, 7, 7) and maps.exact.shape == (3, 7, 7)
    assert maps.v is not None and maps.v.shape == (3, 7, 7)
    assert np.isfinite(maps.q).all(), "on the torus every cell can be stood on"
    model = world.tabular(0)
    space = agent.space
    for f, future in enumerate(FUTURES):
        seq = space.encode((Literal("a"), *parse_future(future)), 3)
        for r, c in [(0, 1), (3, 3), (6, 2), (0, 0)]:
            s = int(maps.states[r, c])
            assert tuple(model.positions[s]) == (r, c)
            with torch.no_grad():
                q = agent.q_values(model.observe([s]), seq[None]).numpy()[0]
                v = agent.sequence_value(model.observe([s]), seq[None]).numpy()[0]
            assert maps.q[f, r, c] == pytest.approx(q.max(), abs=1e-6)
            assert maps.v[f, r, c] == pytest.approx(v, abs=1e-6)
    assert not np.allclose(maps.q[0], maps.q[1]), "the future changes the critic's values"
    assert not np.allclose(maps.q[1], maps.q[2])


def test_exact_optimum_counts_steps_on_the_torus(tiny_agent, letter_world):
    agent = tiny_agent("letter")
    maps = option_heatmaps(agent, letter_world, "a", FUTURES)
    # from (3, 3): nearest a is 6 steps away (either copy, through the wrap-around edges)
    assert maps.steps[0, 3, 3] == 6
    # a then b: the a at (0, 0) is next to b at (0, 6) across the edge: 6 + 1
    assert maps.steps[1, 3, 3] == 7
    # a then b then c: a (0, 0) -> b (0, 6) -> c (6, 2), 6 + 1 + 4 (via a (6, 0): 6 + 2 + 4)
    assert maps.steps[2, 3, 3] == 6 + 1 + 4
    # standing on the a at (0, 0): one step up, across the edge, is the other a
    assert maps.steps[0, 0, 0] == 1
    c, g = agent.config, agent.config.gamma
    assert maps.exact[0, 0, 0] == pytest.approx(c.reward_final - c.step_cost)
    six = -c.step_cost * (1 - g**6) / (1 - g) + g**5 * c.reward_final  # -c each step, R_F last
    assert maps.exact[0, 3, 3] == pytest.approx(six)
    shares = maps.shares(1)
    assert shares[(0, 0)][1] > shares[(6, 0)][1], "with b next, the a beside b is the better one"


def test_room_maps_are_nan_on_walls_and_unreachable_cells_and_follow_the_key(
    tiny_agent, room_world
):
    agent = tiny_agent("room")
    world = room_world
    model = world.tabular(0)
    maps = option_heatmaps(agent, world, "c", [""])
    walls = world.get_layout(0).wall_array()
    assert maps.q.shape == (1, 9, 9)
    assert np.isnan(maps.q[0][walls]).all() and np.isnan(maps.exact[0][walls]).all()
    # without the green key the agent cannot be in the bottom-right room (behind the lock),
    # never in the bottom-left one (no door); the top rooms are open
    assert np.isnan(maps.q[0, 5:8, 5:8]).all() and np.isnan(maps.q[0, 5:8, 1:4]).all()
    assert np.isfinite(maps.q[0, 1:4, 1:4]).all() and np.isfinite(maps.q[0, 1:4, 5:8]).all()
    # standing on the key is holding it
    assert maps.states[3, 2] % 4 == 1
    # from the start (1, 1): 3 steps to the key, 9 from it through the lock to c
    assert maps.steps[0, 1, 1] == 12
    held = option_heatmaps(agent, world, "c", [""], held=(True, False))
    assert np.isfinite(held.q[0, 5:8, 5:8]).all(), "with the key the locked room is open"
    assert np.isnan(held.q[0, 5:8, 1:4]).all()
    assert held.steps[0, 1, 1] == 10, "holding the key saves the detour"
    with torch.no_grad():
        s = int(maps.states[2, 3])
        seq = np.array([[agent.space.index(Literal("c")), agent.space.pad]])
        q = agent.q_values(model.observe([s]), seq).numpy()[0]
    assert maps.q[0, 2, 3] == pytest.approx(q.max(), abs=1e-6)
    assert (cell_states(world, model)[walls] == -1).all()


def test_layout_choice_is_deterministic_and_makes_the_future_matter(tiny_agent):
    agent = tiny_agent("letter")
    world = make_batch("letter", 1)
    futures = [parse_future(f) for f in FUTURES]
    first = choose_layout(world, Literal("a"), futures, agent.space, seed=3, tries=20)
    again = choose_layout(world, Literal("a"), futures, agent.space, seed=3, tries=20)
    assert first == again
    assert (np.array(first[1].letters) == 0).sum() >= 2, "a occurs more than once"


def test_fig10_cli_writes_the_figure_and_its_numbers(tmp_path, tiny_agent):
    agent = tiny_agent("letter")
    path = tmp_path / "agent.pt"
    torch.save(agent.export(), path)
    runner = CliRunner()
    out = tmp_path / "cli"
    args = ["experiment", "fig10", "--checkpoint", str(path), "--out", str(out), "--seed", "1"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert {p.name for p in out.iterdir()} == {"fig10.png", "fig10.svg", "fig10.json"}
    data = json.loads((out / "fig10.json").read_text())
    assert data["futures"] == ["∅", "b", "b ; c"] and data["goal"] == "a" and data["seed"] == 1
    q = np.array(data["q"], dtype=float)
    assert q.shape == (3, 7, 7) and np.isfinite(q).all()
    res = runner.invoke(app, ["experiment", "fig10", "--out", str(out)])
    assert res.exit_code != 0 and "--checkpoint" in res.output
