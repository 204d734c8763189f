"""The exact optimum: hand-made layouts with known answers and a brute force on tiny grids."""

import dataclasses
import itertools

import numpy as np
import pytest

import fdo.envs.grid.oracle as oracle
from fdo.envs import BatchedLetterWorld, BatchedRoomWorld, Layout, make_batch
from fdo.envs.grid.core import reachable
from fdo.envs.grid.oracle import myopic_steps, optimal_steps, optimal_steps_batch
from fdo.logic import TRUE, parse, progress, sample_dnf, satisfies


def _letter(rows, k):
    world = BatchedLetterWorld(num_envs=1, n=len(rows), m=k, k=k)
    world.reset(layouts=[Layout.from_text(rows, world.propositions)])
    return world


def _replay(world, result, formula):
    """Step the oracle's actions in the world: the formula must become true at the last one."""
    f = parse(formula)
    for t, a in enumerate(result.actions):
        world.step(np.array([a]))
        assert world.tabular(0).start == result.states[t + 1]
        f = progress(f, world.symbols(0))
        assert (f == TRUE) == (t == len(result.actions) - 1)


def test_nearest_first_letter_is_the_wrong_choice():
    # 'a' one step left is near but 'b' is far from it; the 'a' two steps right is next to 'b'.
    rows = ["..........", "..........", "....a@..ab", ".........."]
    rows = [r + "." * 0 for r in rows] + ["." * 10] * 6
    world = _letter(rows, k=2)
    model = world.tabular(0)
    assert optimal_steps(model, "a", 20).steps == 1
    result = optimal_steps(model, "a ; b", 20)
    assert result.steps == 4 and result.actions == [1, 1, 1, 1]
    assert myopic_steps(model, ["a", "b"], 20) == 1 + 5
    _replay(world, result, "a ; b")


def test_until_avoids_the_letter_in_the_way():
    rows = [".......", ".......", ".......", "..@ab..", ".......", ".......", "......."]
    world = _letter(rows, k=2)
    model = world.tabular(0)
    assert optimal_steps(model, "b", 20).steps == 2  # straight through 'a'
    result = optimal_steps(model, "!a U b", 20)
    assert result.steps == 4  # around 'a'
    assert optimal_steps(model, "!a U b", 3).steps is None  # the limit is respected
    _replay(world, result, "!a U b")
    world.reset(layouts=[world.get_layout(0)])
    assert optimal_steps(world.tabular(0), "!b U a", 20).steps == 1


def test_negated_literal_choice_and_trivial_tasks():
    world = _letter([".....", ".....", "..@a.", ".....", "....."], k=2)
    model = world.tabular(0)
    assert optimal_steps(model, "!b", 10).steps == 1  # reach anything but b
    assert optimal_steps(model, "!a", 10).steps is None  # only 'a' exists
    assert optimal_steps(model, "b | a", 10).steps == 1
    assert optimal_steps(model, "b", 10).steps is None
    assert optimal_steps(model, TRUE, 10).steps == 0
    assert optimal_steps(model, "a ; a", 10).steps == 3  # off and back on


def test_room_needs_the_key_detour():
    picture = [
        "#########",
        "#@..#...#",
        "#...G.a.#",
        "#$..#...#",
        "#########",
        "#...#...#",
        "#...#...#",
        "#...#...#",
        "#########",
    ]
    world = BatchedRoomWorld(num_envs=1, k=1, m=1)
    layout = Layout.from_text(picture, world.propositions)
    world.reset(layouts=[layout])
    result = optimal_steps(world.tabular(0), "a", 50)
    assert result.steps == 8  # 2 down to the key, then 6 to 'a' through the lock
    _replay(world, result, "a")
    no_key = Layout.from_arrays(layout.letter_array(), layout.agent, layout.wall_array(),
                                (None, None), layout.locks)  # fmt: skip
    world.reset(layouts=[no_key])
    assert optimal_steps(world.tabular(0), "a", 50).steps is None


def _brute_force(model, formula, max_len):
    """Fewest steps over every action sequence up to ``max_len``, checked by ``satisfies``."""
    traces = set()
    for actions in itertools.product(range(4), repeat=max_len):
        s, trace = model.start, []
        for a in actions:
            s = int(model.next_state[s, a])
            trace.append(model.symbols(s))
        traces.add(tuple(trace))
    best = None
    for trace in traces:
        for j in range(max_len + 1):
            if best is not None and j >= best:
                break
            if satisfies(formula, list(trace[:j])):
                best = j
                break
    return best


@pytest.mark.parametrize("seed", range(6))
def test_agrees_with_brute_force_on_tiny_grids(seed):
    rng = np.random.default_rng(seed)
    world = BatchedLetterWorld(num_envs=1, n=3, m=4, k=3)
    world.reset(seed=seed)
    model = world.tabular(0)
    tasks = [sample_dnf(rng, world.propositions, n_terms=(1, 2), term_length=(1, 3))
             for _ in range(6)]  # fmt: skip
    tasks += [parse("!a U b"), parse("(!c U a) ; b"), parse("!a ; (!b U c)")]
    solved = 0
    for task in tasks:
        expected = _brute_force(model, task, 6)
        got = optimal_steps(model, task, 6)
        solved += got.steps is not None and got.steps > 1
        assert got.steps == expected, (str(task), world.render_ansi(0))
        if got.steps is not None:
            assert len(got.actions) == got.steps and len(got.states) == got.steps + 1
    assert solved >= 2  # the comparison is not vacuous


def test_batch_helper():
    world = make_batch("letter", 3)
    world.reset(seed=2)
    results = optimal_steps_batch(world, ["a", "b ; c", "a | e"])
    for b, (task, res) in enumerate(zip(["a", "b ; c", "a | e"], results, strict=True)):
        assert res.steps == optimal_steps(world.tabular(b), task, 75).steps
        assert res.steps is not None and res.steps > 0
    with pytest.raises(ValueError):
        optimal_steps_batch(world, ["a"])


# ---------------------------------------------------------- the solver's other faces


@pytest.mark.parametrize("seed", range(3))
def test_sequence_through_minimum_is_sequence_steps(seed):
    world = make_batch("room", 1)  # walls, a lock, unreachable states
    world.reset(seed=seed)
    model = world.tabular(0)
    for seq in ("c", "a ; b ; c", "b ; a"):
        matches = [model.label == world.propositions.index(x) for x in seq.split(" ; ")]
        through = oracle.sequence_through(model.next_state, matches)
        assert np.array_equal(through.min(axis=1), oracle.sequence_steps(model.next_state, matches))


@pytest.mark.parametrize("env", ["letter", "room"])
def test_sequence_steps_are_the_oracle_of_the_sequence_task_from_every_state(env):
    rng = np.random.default_rng(0)
    world = make_batch(env, 1)
    world.reset(seed=4)
    model = world.tabular(0)
    entry = oracle.entry_steps(model.next_state)
    starts = np.flatnonzero(reachable(model.next_state, model.start))
    for _ in range(3):
        seq = rng.integers(0, len(model.propositions), size=3)  # repeats included
        steps = oracle.sequence_steps(model.next_state, [model.label == i for i in seq], entry)
        task = " ; ".join(model.propositions[i] for i in seq)
        for s in rng.choice(starts, size=12, replace=False):
            res = optimal_steps(dataclasses.replace(model, start=int(s)), task, 200)
            assert steps[s] == (np.inf if res.steps is None else res.steps), (task, s)


def test_entry_steps_count_the_way_back():
    world = BatchedLetterWorld(num_envs=1, n=3, m=1, k=1)
    world.reset(layouts=[Layout.from_text(["@..", "...", "..a"], world.propositions)])
    entry = oracle.entry_steps(world.tabular(0).next_state)
    assert (np.diag(entry) == 2).all(), "on a 3x3 torus: a step off and a step back"
    assert set(np.unique(entry)) == {1.0, 2.0}
    world = make_batch("room", 1)
    world.reset(seed=0)
    model = world.tabular(0)
    corner = int(np.flatnonzero((model.positions == 1).all(axis=1))[0])  # cell (1, 1), no key
    assert oracle.entry_steps(model.next_state)[corner, corner] == 1, "into the wall and stay"


def test_sequence_return_is_the_discounted_sum():
    g, c, rf = 0.9, 0.01, 1.0
    assert oracle.sequence_return(1, g, c, rf) == pytest.approx(rf - c)
    three = -c - g * c - g**2 * c + g**2 * rf
    assert oracle.sequence_return(np.array([3.0, np.inf]), g, c, rf)[0] == pytest.approx(three)
    assert np.isnan(oracle.sequence_return(np.array([3.0, np.inf]), g, c, rf)[1])
    assert oracle.sequence_return(4, 1.0, c, rf) == pytest.approx(rf - 4 * c)


def test_discounted_return_takes_numbers_arrays_and_tensors():
    import torch

    g, c, rf = 0.99, 0.01, 1.0
    steps = np.array([1.0, 2.0, 7.0])
    expected = [sum(-c * g**j for j in range(int(n))) + g ** (n - 1) * rf for n in steps]
    assert oracle.discounted_return(steps, g, c, rf) == pytest.approx(expected)
    assert oracle.discounted_return(2, g, c, rf) == pytest.approx(expected[1])
    tensor = oracle.discounted_return(torch.tensor(steps), g, c, rf)
    assert isinstance(tensor, torch.Tensor) and tensor.numpy() == pytest.approx(expected)
    assert np.array_equal(
        oracle.sequence_return(steps, g, c, rf), oracle.discounted_return(steps, g, c, rf)
    )
