"""Spot, the LTL-to-automata translator behind infinite-horizon tasks (the ``omega`` extra).

`translate` runs ``spot.translate(f, "TGBA", "deterministic")`` in a forked child with a time
limit and hands back plain tables (`fdo.logic.ltl.buchi` reads them as the task's graph), or,
for a guarantee formula, Spot's simplification of it as an `LTL` value (a finite task). Finite
tasks never import Spot.
"""

from __future__ import annotations

import multiprocessing

from fdo.logic.ltl.syntax import LTL
from fdo.logic.ttl.formula import FormulaError

TRANSLATE_SECONDS = 3.0
"""Spot's translation is stopped, and the task refused, after this many seconds."""

EXTRA = "infinite-horizon LTL tasks need Spot: pip install 'fdo[omega]' (the spottl wheel)"


def _spot():
    try:
        import spot
    except ImportError:
        raise FormulaError(EXTRA) from None
    return spot


# ----------------------------------------------------------------- translation (Spot)


def _translate_tables(text: str, events: tuple[frozenset[str], ...], finite_ok: bool = True):
    """Spot's automaton of ``text`` as plain tables: ``(n_states, initial, k, edges)`` with
    ``edges`` a list of ``(src, dst, marks bitmask, event indices it takes)``; if the formula is
    a guarantee (every word that satisfies it has a good prefix: a finite task) whose
    simplification has no G, R or W (with ``finite_ok``), that simplification instead."""
    spot = _spot()
    import buddy

    formula = spot.formula(text)
    if finite_ok and spot.mp_class(formula) in "BG":  # a guarantee: it ends when done
        simple = spot.simplify(formula)
        if simple.is_syntactic_guarantee():
            return _from_spot(spot, simple)  # fdo's own automaton runs it, a finite task
    aut = spot.translate(formula, "TGBA", "deterministic")
    k = aut.num_sets()
    cond = str(aut.get_acceptance())
    if cond == "f":
        return aut.num_states(), aut.get_init_state_number(), -1, []
    if k and cond.replace(" ", "") != "&".join(f"Inf({i})" for i in range(k)):
        raise FormulaError(f"Spot gave an acceptance condition {cond} that is not Büchi")
    names = [str(p) for p in aut.ap()]
    var = {p: aut.register_ap(p) for p in names}
    minterms = []
    for e in events:
        m = buddy.bddtrue
        for p in names:
            m = m & (buddy.bdd_ithvar(var[p]) if p in e else buddy.bdd_nithvar(var[p]))
        minterms.append(m)
    edges = []
    for s in range(aut.num_states()):
        for edge in aut.out(s):
            took = [i for i, m in enumerate(minterms) if (edge.cond & m) != buddy.bddfalse]
            if took:
                mask = sum(1 << i for i in edge.acc.sets())
                edges.append((int(edge.src), int(edge.dst), int(mask), took))
    return aut.num_states(), aut.get_init_state_number(), k, edges


def _from_spot(spot, f) -> LTL:
    """Spot's formula as an `LTL` value (its operators in fdo's: ``a M b`` = ``b U (a & b)``,
    ``a xor b`` = ``!(a <-> b)``)."""
    k = f.kind()
    kids = [_from_spot(spot, g) for g in f]
    if k == spot.op_tt:
        return LTL("true")
    if k == spot.op_ff:
        return LTL("false")
    if k == spot.op_ap:
        return LTL("ap", (f.ap_name(),))
    unary = {spot.op_Not: "!", spot.op_X: "X", spot.op_F: "F", spot.op_G: "G"}
    if k in unary:
        return LTL(unary[k], (kids[0],))
    if k in (spot.op_And, spot.op_Or):
        return LTL("&" if k == spot.op_And else "|", tuple(kids))
    binary = {spot.op_Implies: "->", spot.op_Equiv: "<->", spot.op_U: "U", spot.op_R: "R",
              spot.op_W: "W"}  # fmt: skip
    if k in binary:
        return LTL(binary[k], tuple(kids))
    if k == spot.op_M:
        return LTL("U", (kids[1], LTL("&", (kids[0], kids[1]))))
    if k == spot.op_Xor:
        return LTL("!", (LTL("<->", tuple(kids)),))
    raise FormulaError(f"Spot gave an operator fdo does not read: {f}")


def _child(conn, text, events, finite_ok):
    try:
        conn.send(("ok", _translate_tables(text, events, finite_ok)))
    except BaseException as err:  # sent back to the parent, which raises it
        conn.send(("error", f"{type(err).__name__}: {err}"))
    finally:
        conn.close()


def translate(
    text: str,
    events: tuple[frozenset[str], ...],
    finite_ok: bool = True,
    seconds: float = TRANSLATE_SECONDS,
):
    """`_translate_tables` in a forked child, stopped after ``seconds`` (`FormulaError`)."""
    _spot()  # a missing extra is one clear error, raised here
    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, text, events, finite_ok), daemon=True)
    proc.start()
    child.close()
    try:
        if not parent.poll(seconds):
            raise FormulaError(
                f"Spot did not translate {text!r} within {seconds:g} s: its automaton is too "
                "big (fewer G F conjuncts or propositions would do)"
            )
        kind, value = parent.recv()
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        parent.close()
    if kind == "error":
        raise FormulaError(f"Spot could not translate {text!r}: {value}")
    return value


__all__ = ["EXTRA", "TRANSLATE_SECONDS", "translate"]
