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
    literals,
    propositions,
    sample_dnf,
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
        "t = [sample_dnf(r, p), sample_recursive(r, p)];"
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
