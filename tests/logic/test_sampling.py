"""Task samplers: seeded, satisfiable, within their stated ranges."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from fdo.logic import (
    Literal,
    Reach,
    Sequence,
    Until,
    decompose,
    depth,
    family_sampler,
    is_family,
    literals,
    propositions,
    sample_dnf,
    sample_long_horizon,
    sample_recursive,
    sample_sequence,
    satisfies,
)

from .strategies import witness

PROPS = ("a", "b", "c", "d", "e")


def draws(sampler, seed, n=30, **kwargs):
    rng = np.random.default_rng(seed)
    return [sampler(rng, PROPS, **kwargs) for _ in range(n)]


@pytest.mark.parametrize("sampler", [sample_dnf, sample_recursive])
def test_tasks_are_reproducible(sampler):
    assert draws(sampler, 3) == draws(sampler, 3)
    assert draws(sampler, 3) != draws(sampler, 4)
    shuffled = [sampler(np.random.default_rng(3), set(reversed(PROPS))) for _ in range(1)]
    assert shuffled[0] == draws(sampler, 3, n=1)[0]


@pytest.mark.parametrize("sampler", [sample_dnf, sample_recursive])
def test_tasks_are_satisfiable(sampler):
    for task in draws(sampler, 0, n=100):
        assert propositions(task) <= set(PROPS)
        sequences = decompose(task)
        assert sequences and all(satisfies(task, witness(s)) for s in sequences)


def test_dnf_shape():
    for task in draws(sample_dnf, 1, n=200):
        sequences = decompose(task)
        assert 3 <= len(sequences) <= 5
        assert all(1 <= len(s) <= 5 for s in sequences)
        assert all(a.name != b.name for s in sequences for a, b in zip(s, s[1:], strict=False))
    fixed = draws(sample_dnf, 2, n=20, n_terms=2, term_length=3)
    assert all(len(decompose(t)) == 2 and depth(t) == 3 for t in fixed)


def test_dnf_negation_rate():
    lits = [lit for task in draws(sample_dnf, 5, n=300) for s in decompose(task) for lit in s]
    assert 0.15 < np.mean([lit.negated for lit in lits]) < 0.25
    plain = draws(sample_dnf, 5, n=50, p_negated=0.0)
    assert not any(lit.negated for t in plain for s in decompose(t) for lit in s)


def test_recursive_shape():
    shapes = set()
    for task in draws(sample_recursive, 1, n=200):
        assert isinstance(task, Sequence) and 3 <= len(task.steps) <= 5
        assert depth(task) == len(task.steps)
        for step in task.steps:
            assert isinstance(step, Reach | Until)
            goals = {lit.name for lit in literals(step.goal)}
            assert 1 <= len(goals) <= 2
            assert all(not lit.negated for lit in literals(step.goal))
            if isinstance(step, Until):
                assert step.hold.negated and step.hold.name not in goals
            shapes.add((type(step), len(goals)))
    assert len(shapes) == 4  # reach or until, one goal or two: all occur
    assert all(len(t.steps) == 4 for t in draws(sample_recursive, 0, n=10, depth=4))


def test_sequence_shape():
    for s in draws(sample_sequence, 0, n=200, length=(1, 6)):
        assert 1 <= len(s) <= 6 and all(isinstance(lit, Literal) for lit in s)
        assert all(a != b for a, b in zip(s, s[1:], strict=False))
    assert draws(sample_sequence, 7, length=4) == draws(sample_sequence, 7, length=4)
    assert not any(
        lit.negated for s in draws(sample_sequence, 0, length=5, p_negated=0) for lit in s
    )


@pytest.mark.parametrize("d", [1, 2, 3, 5])
def test_long_horizon_shape(d):
    tasks = draws(sample_long_horizon, d, n=50, depth=d)
    for task in tasks:
        assert depth(task) == d
        sequences = decompose(task)
        assert len(sequences) == 3 and len({tuple(s) for s in sequences}) == 3
        for s in sequences:
            assert len(s) == d and not any(lit.negated for lit in s)
            assert len({lit.name for lit in s}) == d, "no letter twice within a term"
            assert satisfies(task, witness(s))
        assert propositions(task) <= set(PROPS)
    five = draws(sample_long_horizon, 0, n=20, depth=2, n_terms=5)
    assert all(len(decompose(t)) == 5 and depth(t) == 2 for t in five)


def test_long_horizon_is_reproducible():
    assert draws(sample_long_horizon, 3, depth=4) == draws(sample_long_horizon, 3, depth=4)
    assert draws(sample_long_horizon, 3, depth=4) != draws(sample_long_horizon, 4, depth=4)
    shuffled = sample_long_horizon(np.random.default_rng(3), set(reversed(PROPS)), 4)
    assert shuffled == draws(sample_long_horizon, 3, n=1, depth=4)[0]


def test_long_horizon_rejects_what_it_cannot_draw():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="depth 6 needs at least 6 propositions"):
        sample_long_horizon(rng, PROPS, 6)
    for bad in (0, -1, 2.0, True):
        with pytest.raises(ValueError, match="depth must be an int"):
            sample_long_horizon(rng, PROPS, bad)
    with pytest.raises(ValueError, match="n_terms must be an int"):
        sample_long_horizon(rng, PROPS, 2, n_terms=0)
    with pytest.raises(ValueError, match="only 2 distinct terms"):
        sample_long_horizon(rng, ["a", "b"], 2)  # a;b and b;a only
    assert len(decompose(sample_long_horizon(rng, ["a", "b", "c"], 3, n_terms=6))) == 6


def test_family_specs():
    rng = np.random.default_rng(0)
    for spec in ("dnf", "recursive", "long:4"):
        assert is_family(spec)
        assert propositions(family_sampler(spec)(rng, PROPS)) <= set(PROPS)
    assert depth(family_sampler("long:4")(rng, PROPS)) == 4
    assert not is_family("a ; b") and not is_family("long")
    for bad in ("long:", "long:x", "long:0", "long:-2", "long:4.5", "long: 4"):
        with pytest.raises(ValueError, match="long:D needs a depth D that is an integer >= 1"):
            family_sampler(bad)
    with pytest.raises(ValueError, match="unknown task family 'lnog:4'"):
        family_sampler("lnog:4")
    with pytest.raises(ValueError, match="depth 7 needs at least 7 propositions"):
        family_sampler("long:7")(rng, PROPS)


def test_samplers_reject_too_small_vocabularies():
    rng = np.random.default_rng(0)
    for sampler in (sample_dnf, sample_recursive):
        with pytest.raises(ValueError):
            sampler(rng, ["a"])
    with pytest.raises(ValueError):
        sample_sequence(rng, ["a"], 3)
    with pytest.raises(ValueError):
        sample_dnf(rng, PROPS, n_terms=(4, 2))


def test_tasks_do_not_depend_on_the_hash_seed():
    code = (
        "import numpy as np; from fdo.logic import sample_dnf, sample_recursive, decompose;"
        "r = np.random.default_rng(11); p = {'a', 'b', 'c', 'd', 'e'};"
        "from fdo.logic import sample_long_horizon as lh;"
        "t = [sample_dnf(r, p), sample_recursive(r, p), lh(r, p, 4)];"
        "print([str(x) for x in t], [[str(l) for l in s] for s in decompose(t[0])])"
    )
    outputs = {
        subprocess.run(
            [sys.executable, "-c", code],
            env={**os.environ, "PYTHONHASHSEED": seed},
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        for seed in ("1", "2")
    }
    assert len(outputs) == 1
