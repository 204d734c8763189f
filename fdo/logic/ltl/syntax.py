"""Linear temporal logic: formulas, their parser and their negation normal form.

The task language of the systems fdo is compared with (LTL2Action, DeepLTL, GCRL-LTL), beside
TTL. Text syntax::

    atoms     a, wood, red_zone     lowercase names [a-z_][a-z0-9_]*; true, false
    unary     ! (or ¬)  X  F  G     negation, next, eventually, always
    binary    U  R  W               until, release, weak until (right-associative)
              &  (&&, ∧)            and
              |  (||, ∨)            or
              -> (=>, →)            implies
              <-> (<=>, ↔)          equivalence

Precedence, tightest first: the unary operators, then ``U R W``, ``&``, ``|``, and last ``->``
and ``<->`` at one level, right-associative (Spot's grammar: ``a -> b <-> c`` is
``a -> (b <-> c)``, ``a <-> b -> c`` is ``a <-> (b -> c)``), so ``!a U b & F c`` is
``((!a) U b) & (F c)`` and ``a -> b | c`` is ``a -> (b | c)``. tests/logic/test_ltl.py compares
the parse with Spot's on random formulas where Spot is installed. Runs of operator letters
may be written together: ``GFa`` is ``G F a``.

Values are `LTL` named tuples (hashable; ``str`` prints text that parses back to an equal
value). `nnf` rewrites a formula with negation on atoms only, over ``& | X U R`` (``F φ`` is
``true U φ``, ``G φ`` is ``false R φ``, ``φ W ψ`` is ``ψ R (ψ | φ)``): the form that
`fdo.logic.ltl.automaton` progresses.
"""

from __future__ import annotations

import re
from typing import NamedTuple

from fdo.logic.ttl.formula import FormulaError

MAX_LTL_DEPTH = 64
"""The deepest an LTL formula may nest (operators inside operators); deeper text is refused
with a `FormulaError`, so that no function of the package meets Python's recursion limit."""


class LTL(NamedTuple):
    """One node: ``op`` is ``"ap"`` (``args`` = (name,)), ``"true"``, ``"false"``, ``"!"``,
    ``"X"``, ``"F"``, ``"G"``, ``"&"``, ``"|"``, ``"->"``, ``"<->"``, ``"U"``, ``"R"``, ``"W"``;
    the NNF adds ``"nap"`` (a negated atom) and n-ary ``&`` / ``|``."""

    op: str
    args: tuple = ()

    def __str__(self) -> str:
        return _show(self, 0)


TRUE_LTL = LTL("true")
FALSE_LTL = LTL("false")


def ap(name: str) -> LTL:
    return LTL("ap", (name,))


# ----------------------------------------------------------------- printing

_LEVEL = {"<->": 1, "->": 1, "|": 2, "&": 3, "U": 4, "R": 4, "W": 4}


def _show(f: LTL, outer: int) -> str:
    op = f.op
    if op == "ap":
        return f.args[0]
    if op == "nap":
        return "!" + f.args[0]
    if op in ("true", "false"):
        return op
    if op in ("!", "X", "F", "G"):
        return op + ("" if op == "!" else " ") + _show(f.args[0], 5)
    level = _LEVEL[op]
    if op in ("&", "|"):  # left-associative: a left operand of the same op needs no parens
        first, *rest = f.args
        parts = [_show(first, level + 1)]  # a nested chain keeps its brackets
        parts += [_show(a, level + 1) for a in rest]
        # U / R / W under & and | are bracketed although they bind tighter, for the reader
        parts = [f"({p})" if a.op in ("U", "R", "W") else p for a, p in zip(f.args, parts)]
        text = f" {op} ".join(parts)
    else:  # right-associative binaries: the left operand binds one tighter
        text = f"{_show(f.args[0], level + 1)} {op} {_show(f.args[1], level)}"
    return f"({text})" if level < outer else text


# ----------------------------------------------------------------- parsing

_TOKEN = re.compile(
    r"\s*(?:(?P<name>[a-z_][a-z0-9_]*)|(?P<ops>[XFGURW]+)|"
    r"(?P<sym><->|<=>|->|=>|&&|\|\||[()!&|¬∧∨→↔]))"
)
_ALIASES = {"<=>": "<->", "↔": "<->", "=>": "->", "→": "->", "&&": "&", "∧": "&"}
_ALIASES |= {"||": "|", "∨": "|", "¬": "!"}


def _tokens(text: str) -> list[tuple[str, int]]:
    out, pos = [], 0
    while True:
        while pos < len(text) and text[pos].isspace():
            pos += 1
        if pos == len(text):
            return out
        m = _TOKEN.match(text, pos)
        if m is None:
            raise FormulaError(f"unexpected character {text[pos]!r}", pos, text)
        start = m.start(m.lastgroup)
        if m.lastgroup == "ops":  # "GF" is G F; each letter its own token
            out.extend((ch, start + i) for i, ch in enumerate(m.group("ops")))
        else:
            token = m.group(m.lastgroup)
            out.append((_ALIASES.get(token, token), start))
        pos = m.end()


class _Parser:
    def __init__(self, text: str):
        self.text = text
        self.toks = _tokens(text)
        self.i = 0
        self.depth = 0

    def peek(self) -> str | None:
        return self.toks[self.i][0] if self.i < len(self.toks) else None

    def where(self) -> int:
        return self.toks[self.i][1] if self.i < len(self.toks) else len(self.text)

    def fail(self, message: str) -> FormulaError:
        return FormulaError(message, self.where(), self.text)

    def enter(self) -> None:
        self.depth += 1
        if self.depth > MAX_LTL_DEPTH:
            raise self.fail(f"formula nested deeper than MAX_LTL_DEPTH = {MAX_LTL_DEPTH}")

    def binary(self, level: int) -> LTL:
        """Levels 1 ``-> <->`` (right), 2 ``|``, 3 ``&``, 4 ``U R W`` (right)."""
        if level == 5:
            return self.unary()
        ops = {1: ("->", "<->"), 2: ("|",), 3: ("&",), 4: ("U", "R", "W")}[level]
        left = self.binary(level + 1)
        if level in (1, 4):  # right-associative
            if self.peek() in ops:
                op = self.toks[self.i][0]
                self.i += 1
                self.enter()
                right = self.binary(level)
                self.depth -= 1
                return LTL(op, (left, right))
            return left
        parts = [left]  # a chain a & b & c is one n-ary node: its length is no nesting
        while self.peek() in ops:
            self.i += 1
            parts.append(self.binary(level + 1))
        return parts[0] if len(parts) == 1 else LTL(ops[0], tuple(parts))

    def unary(self) -> LTL:
        tok = self.peek()
        if tok in ("!", "X", "F", "G"):
            self.i += 1
            self.enter()
            inner = self.unary()
            self.depth -= 1
            return LTL(tok, (inner,))
        if tok == "(":
            self.i += 1
            self.enter()
            inner = self.binary(1)
            self.depth -= 1
            if self.peek() != ")":
                raise self.fail("expected ')'")
            self.i += 1
            return inner
        if tok is None:
            raise self.fail("unexpected end of formula")
        if tok in ("true", "false"):
            self.i += 1
            return LTL(tok)
        if re.fullmatch(r"[a-z_][a-z0-9_]*", tok):
            self.i += 1
            return ap(tok)
        raise self.fail(f"unexpected {tok!r}")


def parse_ltl(text: str) -> LTL:
    """Parse LTL text (module docstring); `FormulaError` with the position if it is not LTL."""
    if not isinstance(text, str):
        raise TypeError(f"expected LTL text, got {type(text).__name__}")
    parser = _Parser(text)
    if not parser.toks:
        raise FormulaError("empty formula", 0, text)
    formula = parser.binary(1)
    if parser.peek() is not None:
        raise parser.fail(f"unexpected {parser.peek()!r} after a complete formula")
    return formula


def atoms(formula: LTL) -> frozenset[str]:
    """The proposition names ``formula`` mentions."""
    if formula.op in ("ap", "nap"):
        return frozenset(formula.args)
    if formula.op in ("true", "false"):
        return frozenset()
    return frozenset().union(*(atoms(a) for a in formula.args))


# ----------------------------------------------------------------- negation normal form


def _flat(op: str, parts: list[LTL]) -> LTL:
    unit, zero = (TRUE_LTL, FALSE_LTL) if op == "&" else (FALSE_LTL, TRUE_LTL)
    out: dict[LTL, None] = {}
    for p in parts:
        for q in p.args if p.op == op else (p,):
            if q == zero:
                return zero
            if q != unit:
                out[q] = None
    if not out:
        return unit
    return next(iter(out)) if len(out) == 1 else LTL(op, tuple(out))


def nnf(formula: LTL, negate: bool = False) -> LTL:
    """``formula`` (negated if ``negate``) over ``true false ap nap & | X U R`` only."""
    op, args = formula
    if op == "ap":
        return LTL("nap", args) if negate else formula
    if op == "nap":
        return LTL("ap", args) if negate else formula
    if op in ("true", "false"):
        return LTL("false" if (op == "true") == negate else "true")
    if op == "!":
        return nnf(args[0], not negate)
    if op in ("&", "|"):
        dual = {"&": "|", "|": "&"}[op] if negate else op
        return _flat(dual, [nnf(a, negate) for a in args])
    if op == "->":  # a -> b  ==  !a | b
        return nnf(LTL("|", (LTL("!", (args[0],)), args[1])), negate)
    if op == "<->":  # (a & b) | (!a & !b); its negation (a & !b) | (!a & b)
        a, b = args
        na, nb = LTL("!", (a,)), LTL("!", (b,))
        if negate:
            return nnf(LTL("|", (LTL("&", (a, nb)), LTL("&", (na, b)))))
        return nnf(LTL("|", (LTL("&", (a, b)), LTL("&", (na, nb)))))
    if op == "X":  # X is self-dual on infinite traces
        return LTL("X", (nnf(args[0], negate),))
    if op == "F":
        return nnf(LTL("U", (TRUE_LTL, args[0])), negate)
    if op == "G":
        return nnf(LTL("R", (FALSE_LTL, args[0])), negate)
    if op == "W":  # a W b  ==  b R (b | a)
        a, b = args
        return nnf(LTL("R", (b, LTL("|", (b, a)))), negate)
    if op in ("U", "R"):
        a, b = (nnf(x, negate) for x in args)
        return LTL({"U": "R", "R": "U"}[op] if negate else op, (a, b))
    raise TypeError(f"not an LTL formula: {formula!r}")


__all__ = ["FALSE_LTL", "LTL", "MAX_LTL_DEPTH", "TRUE_LTL", "ap", "atoms", "nnf", "parse_ltl"]
