"""Infinite-horizon LTL tasks (`fdo.logic.BuchiTask`) and `accepts_lasso`, against an
independent LTL evaluator over lasso words, plus hand-made traces of the accepting visits,
`falsifying` and `candidates`.

The evaluator below is written from the textbook semantics and imports nothing of fdo's
semantics: a lasso word ``prefix (cycle)^ω`` has positions ``0 .. len(prefix) + len(cycle) - 1``,
the successor of the last one being the cycle's start; each subformula is the set of positions
where it holds, ``U`` / ``F`` a least fixpoint, ``R`` / ``G`` / ``W`` a greatest one.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("spot")

from fdo.logic import (  # noqa: E402
    FALSE,
    TRUE,
    BuchiTask,
    FormulaError,
    Literal,
    accepts_lasso,
    advance,
    candidates,
    falsifying,
    is_rejected,
    parse_task,
)
from fdo.logic.ltl.syntax import LTL, nnf, parse_ltl  # noqa: E402

# ----------------------------------------------------------------- the independent evaluator


def holds(formula: LTL, prefix, cycle) -> bool:
    """Whether the infinite word ``prefix (cycle)^ω`` satisfies ``formula`` at position 0."""
    word = [frozenset(s) for s in prefix] + [frozenset(s) for s in cycle]
    assert cycle, "a lasso's cycle holds at least one step"
    n, start = len(word), len(prefix)
    succ = [i + 1 if i + 1 < n else start for i in range(n)]
    everywhere = frozenset(range(n))

    def pre(positions: frozenset[int]) -> frozenset[int]:
        return frozenset(i for i in range(n) if succ[i] in positions)

    def fixpoint(step, start_with: frozenset[int]) -> frozenset[int]:
        z = start_with
        while True:
            nxt = step(z)
            if nxt == z:
                return z
            z = nxt

    def ev(f: LTL) -> frozenset[int]:
        op, args = f.op, f.args
        if op == "ap":
            return frozenset(i for i in range(n) if args[0] in word[i])
        if op == "true":
            return everywhere
        if op == "false":
            return frozenset()
        if op == "!":
            return everywhere - ev(args[0])
        if op == "&":
            out = everywhere
            for a in args:
                out &= ev(a)
            return out
        if op == "|":
            out = frozenset()
            for a in args:
                out |= ev(a)
            return out
        if op == "->":
            return (everywhere - ev(args[0])) | ev(args[1])
        if op == "<->":
            x, y = ev(args[0]), ev(args[1])
            return (x & y) | ((everywhere - x) & (everywhere - y))
        if op == "X":
            return pre(ev(args[0]))
        if op == "F":  # mu Z. x | X Z
            x = ev(args[0])
            return fixpoint(lambda z: x | pre(z), frozenset())
        if op == "G":  # nu Z. x & X Z
            x = ev(args[0])
            return fixpoint(lambda z: x & pre(z), everywhere)
        if op == "U":  # mu Z. y | (x & X Z)
            x, y = ev(args[0]), ev(args[1])
            return fixpoint(lambda z: y | (x & pre(z)), frozenset())
        if op == "R":  # nu Z. y & (x | X Z)
            x, y = ev(args[0]), ev(args[1])
            return fixpoint(lambda z: y & (x | pre(z)), everywhere)
        if op == "W":  # nu Z. y | (x & X Z)
            x, y = ev(args[0]), ev(args[1])
            return fixpoint(lambda z: y | (x & pre(z)), everywhere)
        raise ValueError(f"unknown operator {op!r}")

    return 0 in ev(formula)


def _ap(name: str) -> LTL:
    return LTL("ap", (name,))


def _op(op: str, *args: LTL) -> LTL:
    return LTL(op, tuple(args))


A, B, C = _ap("a"), _ap("b"), _ap("c")
EMPTY, SA, SB = frozenset(), frozenset({"a"}), frozenset({"b"})


@pytest.mark.parametrize(
    "formula, prefix, cycle, expected",
    [
        (_op("G", _op("F", A)), [], [SA, EMPTY], True),
        (_op("G", _op("F", A)), [SA], [EMPTY], False),
        (_op("F", _op("G", A)), [], [SA, EMPTY], False),
        (_op("F", _op("G", A)), [EMPTY, SB], [SA], True),
        (_op("X", A), [], [SB, SA], True),
        (_op("X", A), [], [SA, SB], False),
        (_op("X", _op("X", A)), [], [SB, SA], False),
        (_op("X", _op("X", A)), [SB], [SA, SB], False),
        (_op("X", _op("X", A)), [SB], [SB, SA], True),
        (_op("X", A), [SB], [SA], True),  # X wraps from the prefix into the cycle
        (_op("X", _op("X", A)), [], [SA, SB], True),  # and from the cycle's end to its start
        (_op("U", A, B), [SA, SA], [SB], True),
        (_op("U", A, B), [], [SA], False),
        (_op("W", A, B), [], [SA], True),
        (_op("W", A, B), [SA, EMPTY], [SB], False),
        (_op("R", B, A), [], [SA], True),  # b never releases a: a must hold forever
        (_op("R", B, A), [SA], [SB], False),  # the releasing step must hold a too
        (_op("R", _op("false"), A), [], [SA], True),
        (_op("<->", A, _op("X", B)), [SA, SB], [EMPTY], True),
        (_op("->", A, _op("G", A)), [SB], [SA], True),
        (_op("&", A, B, C), [], [SA], False),
        (_op("|", C, B, A), [], [SA], True),
    ],
)
def test_evaluator_hand_cases(formula, prefix, cycle, expected):
    assert holds(formula, prefix, cycle) is expected


# ----------------------------------------------------------------- random formulas and words

UNARY = ("!", "X", "F", "G")
BINARY = ("&", "|", "->", "<->", "U", "R", "W")


def random_formula(rng: np.random.Generator, props: tuple[str, ...], depth: int) -> LTL:
    if depth == 0 or rng.random() < 0.25:
        r = rng.random()
        if r < 0.05:
            return LTL("true")
        if r < 0.09:
            return LTL("false")
        return _ap(props[int(rng.integers(len(props)))])
    if rng.random() < 0.45:
        return LTL(UNARY[int(rng.integers(len(UNARY)))], (random_formula(rng, props, depth - 1),))
    op = BINARY[int(rng.integers(len(BINARY)))]
    return LTL(op, (random_formula(rng, props, depth - 1), random_formula(rng, props, depth - 1)))


def random_word(rng: np.random.Generator, props: tuple[str, ...]):
    """A lasso word of single events: each step the empty set or one proposition."""
    steps = (frozenset(),) + tuple(frozenset((p,)) for p in props)

    def draw(k: int) -> list[frozenset[str]]:
        return [steps[int(rng.integers(len(steps)))] for _ in range(k)]

    return draw(int(rng.integers(0, 5))), draw(int(rng.integers(1, 5)))


def _has_release(f: LTL) -> bool:
    """Whether the NNF formula ``f`` has an R (a G / R / W obligation): not syntactically
    co-safe."""
    return f.op == "R" or any(isinstance(a, LTL) and _has_release(a) for a in f.args)


N_FORMULAS = 400
N_WORDS = 10


@pytest.mark.parametrize("seed", range(3))
def test_accepts_lasso_matches_the_independent_semantics(seed):
    """``accepts_lasso(parse_task("ltl:" + text), prefix, cycle)`` against `holds`.

    * an infinite-horizon task (`BuchiTask`): equal on every word;
    * a finite task (`AutomatonTask`): equal on every word (satisfaction is "some prefix is a
      good prefix", exact because only guarantee formulas become finite tasks);
    * ``TRUE``: satisfied on every word; ``FALSE``: on none.
    """
    rng = np.random.default_rng(seed)
    drawn = refused = 0
    kinds = {"infinite": 0, "finite_exact": 0, "finite_sound": 0, "constant": 0}
    for _ in range(N_FORMULAS):
        props = ("a", "b", "c")[: int(rng.integers(2, 4))]
        formula = random_formula(rng, props, int(rng.integers(1, 5)))
        text = str(formula)
        drawn += 1
        try:
            task = parse_task("ltl:" + text)
        except FormulaError as err:
            message = str(err)
            assert "never be satisfied" in message or "several propositions" in message, message
            refused += 1
            continue
        if task is TRUE or task is FALSE:
            kind = "constant"
        elif task.infinite:
            assert isinstance(task, BuchiTask)
            kind = "infinite"
        elif _has_release(nnf(formula)):
            kind = "finite_sound"
        else:
            kind = "finite_exact"
        kinds[kind] += 1
        for _ in range(N_WORDS):
            prefix, cycle = random_word(rng, props)
            want = holds(formula, prefix, cycle)
            context = f"{text!r} on {[sorted(s) for s in prefix]} ({[sorted(s) for s in cycle]})^ω"
            if task is TRUE:
                assert want, f"parse_task gave TRUE but the formula fails: {context}"
                continue
            if task is FALSE:
                assert not want, f"parse_task gave FALSE but the formula holds: {context}"
                continue
            got = accepts_lasso(task, prefix, cycle)
            assert got == want, f"{kind}: accepts_lasso {got}, LTL {want}: {context}"
    checked = drawn - refused
    assert checked >= 0.8 * drawn, (refused, drawn)
    assert kinds["infinite"] >= 0.1 * checked, kinds
    assert kinds["finite_exact"] + kinds["finite_sound"] >= 0.3 * checked, kinds
    assert kinds["finite_exact"] >= 0.1 * checked, kinds


def test_text_accepted_by_accepts_lasso():
    assert accepts_lasso("ltl:G F a & G F b", [], [{"a"}, {"b"}])
    assert not accepts_lasso("ltl:G F a & G F b", [{"b"}], [{"a"}])
    assert accepts_lasso("ltl:F (a & F b)", [{"a"}, set()], [{"b"}])
    with pytest.raises(ValueError):
        accepts_lasso("ltl:G F a", [{"a"}], [])


@pytest.mark.parametrize(
    "text, prefix, cycle",
    [
        ("a | G b", [], [{"b"}]),  # b^ω satisfies it with no good prefix
        ("G a <-> X a", [], [{"a"}]),
        ("!(b U a)", [], [{"b"}]),  # a safety formula that b^ω satisfies, no good prefix
        ("a W b", [], [{"a"}]),
    ],
)
def test_formulas_that_are_no_guarantee_are_infinite_tasks(text, prefix, cycle):
    assert parse_task("ltl:" + text).infinite  # Spot: not a guarantee, so a task that never ends
    assert holds(parse_ltl(text), prefix, cycle)  # the word satisfies the formula
    assert accepts_lasso("ltl:" + text, prefix, cycle)


# ----------------------------------------------------------------- accepting visits


def _visits(text: str, word):
    task = parse_task("ltl:" + text)
    assert isinstance(task, BuchiTask)
    out = []
    for symbols in word:
        task, visit = advance(task, symbols)
        out.append(bool(visit))
    return task, [i for i, v in enumerate(out) if v]


def test_visits_gf_a_and_gf_b_count_rounds():
    # a a b | {} b a | c b: a round completes once both a and b were read since the last
    # visit: at the first b (index 2) and at the a of index 5; c is no proposition of the task
    word = [{"a"}, {"a"}, {"b"}, set(), {"b"}, {"a"}, {"c"}, {"b"}]
    task, visits = _visits("G F a & G F b", word)
    assert visits == [2, 5]
    assert not is_rejected(task)


def test_visits_fg_x_count_steps_after_entering():
    # a visit on each step in x whose previous step was in x too
    word = [{"x"}, {"x"}, {"x"}, set(), {"x"}, {"x"}]
    task, visits = _visits("F G x", word)
    assert visits == [1, 2, 5]
    assert not is_rejected(task)


def test_visits_safety_every_step_until_rejected():
    task = parse_task("ltl:G !a")
    assert isinstance(task, BuchiTask) and task.automaton.marks == 0
    for symbols in [set(), {"b"}, set(), {"c"}]:
        task, visit = advance(task, symbols)
        assert visit and not is_rejected(task)
    task, visit = advance(task, {"a"})
    assert not visit and is_rejected(task)
    task, visit = advance(task, set())
    assert not visit and is_rejected(task)


def test_visits_gf_e_then_f_without_a():
    # e f: a round (index 1); e a f: a in between, none; e {} f: a round (index 7)
    word = [{"e"}, {"f"}, {"e"}, {"a"}, {"f"}, {"e"}, set(), {"f"}]
    task, visits = _visits("G F (e & (!a U f))", word)
    assert visits == [1, 7]
    assert not is_rejected(task)


# ----------------------------------------------------------------- falsifying and candidates


def test_falsifying_names_the_forbidden_proposition():
    task = parse_task("ltl:G F blue & G F green & G !magenta")
    assert falsifying(task, ["blue", "green", "magenta", "yellow"]) == {"magenta"}


def test_candidates_alternate_for_two_recurrences():
    cands = candidates(parse_task("ltl:G F a & G F b"), 5)
    names = [tuple(lit.name for lit in c.sequence) for c in cands]
    assert any(s[:4] == ("a", "b", "a", "b") for s in names), names
    assert any(s[:4] == ("b", "a", "b", "a") for s in names), names
    assert all(c.hold is None for c in cands)


def test_candidates_hold_for_fg():
    cands = candidates(parse_task("ltl:F G blue"), 5)
    assert cands
    assert all(c.hold == Literal("blue") for c in cands), cands
    assert all(c.sequence and c.sequence[-1] == Literal("blue") for c in cands), cands
