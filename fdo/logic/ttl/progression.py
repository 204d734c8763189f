"""Exact progression of a task through one step, and the unsafe symbols of Algorithm 2.

``prog(σ, φ)`` is the task that the rest of the trace must satisfy. It keeps every way the step
could have been used: after ``a`` in ``a ; (!d U e)`` both "that ``a`` was the one" and "wait for
a later ``a``" survive. These are the (Antimirov) partial derivatives of ``φ``; kept as a flat,
deduplicated choice there are finitely many of them, so formulas stay bounded along any trace.

A whole task is then simplified by subsumption: an option whose satisfying traces are all
satisfying traces of another option is dropped (see :func:`implies`). This turns
``(diamond ; ax) | (wood ; diamond ; ax)`` into ``diamond ; ax``.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache

from fdo.logic.ttl.formula import (
    FALSE,
    TRUE,
    Choice,
    Constant,
    Formula,
    LiteralLike,
    Reach,
    Sequence,
    Until,
    _symbols,
    choice,
    literals,
    seq,
)


def _step(formula: Formula, symbols: frozenset[str]) -> tuple[bool, list[Formula]]:
    """Whether ``formula`` (started now) completes at this step, and what may still complete it
    later: the options of the residual, none meaning it can no longer complete."""
    if isinstance(formula, Reach):
        return formula.goal.reached(symbols), [formula]
    if isinstance(formula, Until):
        return formula.goal.reached(symbols), [formula] if formula.hold.held(symbols) else []
    if isinstance(formula, Choice):
        done, residual = False, []
        for option in formula.options:
            option_done, option_residual = _step(option, symbols)
            done |= option_done
            residual.extend(option_residual)
        return done, residual
    if isinstance(formula, Sequence):
        first, rest = formula.steps[0], seq(*formula.steps[1:])
        first_done, first_residual = _step(first, symbols)
        residual = [seq(r, rest) for r in first_residual]
        if first_done:  # the rest starts at the next step
            residual.append(rest)
        return False, residual
    raise TypeError(f"not a formula: {formula!r}")


@lru_cache(maxsize=1 << 16)
def _progress(formula: Formula, symbols: frozenset[str]) -> Formula:
    if isinstance(formula, Constant):
        return formula
    if not isinstance(formula, Formula):  # another task kind: its own step (fdo.logic.task)
        return formula.advance(symbols)[0]
    done, residual = _step(formula, symbols)
    return TRUE if done else simplify(choice(*residual))


def progress(formula: Formula, symbols: Iterable[str]) -> Formula:
    """Progress ``formula`` through one step whose true propositions are ``symbols``."""
    return _progress(formula, _symbols(symbols))


def unsafe_symbols(formula: Formula, propositions: Iterable[str]) -> set[str]:
    """The propositions ``q`` whose occurrence alone falsifies the task: prog({q}, φ) = false."""
    return {q for q in propositions if _progress(formula, frozenset((q,))) == FALSE}


@lru_cache(maxsize=1 << 16)
def simplify(formula: Formula) -> Formula:
    """Drop every option of a top-level choice that implies another one.

    Exact for a whole task (same satisfying traces), not for a sub-formula: inside
    ``(ψ | ψ') ; rest`` an option's completion time matters, not only whether it completes.
    """
    if not isinstance(formula, Choice):
        return formula
    options = formula.options  # sorted, so the kept one of two equivalent options is fixed
    kept = [
        o
        for i, o in enumerate(options)
        if not any(
            j != i and implies(o, other) and (j < i or not implies(other, o))
            for j, other in enumerate(options)
        )
    ]
    return choice(*kept)


def _reached_implies(a: LiteralLike, b: LiteralLike) -> bool:
    """Sound check: whenever ``a`` is reached, ``b`` is."""
    targets = literals(b)
    for x in literals(a):
        if x in targets:
            continue
        # a positive x is "something other than y" for every y != x
        if not x.negated and any(t.negated and t.name != x.name for t in targets):
            continue
        return False
    return True


def _held_implies(a: LiteralLike, b: LiteralLike) -> bool:
    """Sound check: whenever ``a`` is held, ``b`` is."""
    return set(literals(a)) <= set(literals(b))


def _same_time_implies(p: Formula, q: Formula) -> bool:
    """Sound check: whenever ``p`` started at ``i`` completes at ``j``, so does ``q``."""
    if p == q:
        return True
    if isinstance(p, Choice):
        return all(_same_time_implies(o, q) for o in p.options)
    if isinstance(q, Choice):
        return any(_same_time_implies(p, o) for o in q.options)
    if isinstance(q, Reach):
        return isinstance(p, Reach | Until) and _reached_implies(p.goal, q.goal)
    if isinstance(q, Until):
        return (
            isinstance(p, Until)
            and _held_implies(p.hold, q.hold)
            and _reached_implies(p.goal, q.goal)
        )
    if isinstance(p, Sequence) and isinstance(q, Sequence) and len(p.steps) == len(q.steps):
        return all(map(_same_time_implies, p.steps, q.steps))
    return False


def _start_free(formula: Formula) -> bool:
    """Whether starting ``formula`` earlier never loses a completion (no hold to keep)."""
    if isinstance(formula, Reach):
        return True
    if isinstance(formula, Sequence):
        return _start_free(formula.steps[0])
    if isinstance(formula, Choice):
        return all(map(_start_free, formula.options))
    return False


def _steps(formula: Formula) -> tuple[Formula, ...]:
    return formula.steps if isinstance(formula, Sequence) else (formula,)


@lru_cache(maxsize=1 << 16)
def implies(phi: Formula, psi: Formula) -> bool:
    """Sound (not complete) check that every trace satisfying ``phi`` satisfies ``psi``.

    True when ``psi``'s steps embed in order into ``phi``'s, each implied at the same time by the
    step it is matched with, and every ``psi`` step that starts earlier than its match (the
    first, or one after a skipped ``phi`` step) is start-free (a reach, not an until).
    """
    if phi == psi or psi == TRUE or phi == FALSE:
        return True
    if isinstance(phi, Constant) or isinstance(psi, Constant):
        return False
    if isinstance(phi, Choice):
        return all(implies(o, psi) for o in phi.options)
    if _embeds(_steps(phi), _steps(psi)):
        return True
    return isinstance(psi, Choice) and any(implies(phi, o) for o in psi.options)


def _embeds(p: tuple[Formula, ...], q: tuple[Formula, ...]) -> bool:
    """Whether ``q`` embeds in order into ``p`` (see :func:`implies`): ``q[r]`` matched with a
    ``p[k]`` that implies it at the same time, where ``k`` is the next free step of ``p`` unless
    ``q[r]`` is start-free. A depth-first search with an explicit stack, since chains may be far
    longer than Python's recursion limit; ``failed`` holds the ``(r, i)`` that cannot embed."""
    n, m = len(p), len(q)
    failed: set[tuple[int, int]] = set()
    stack = [[0, 0, 0]]  # q[r:] into p[i:], trying p[k] next for q[r]
    while stack:
        frame = stack[-1]
        r, i, k = frame
        step = q[r]
        last = n - (m - r) if _start_free(step) else min(i, n - (m - r))
        while k <= last:
            if (r + 1, k + 1) not in failed and _same_time_implies(p[k], step):
                break
            k += 1
        if k > last:
            failed.add((r, i))
            stack.pop()
            continue
        if r + 1 == m:
            return True
        frame[2] = k + 1
        stack.append([r + 1, k + 1, k + 1])
    return False
