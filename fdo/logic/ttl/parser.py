"""Parser for the text form of TTL formulas.

Precedence, tightest first: ``!``, ``U``, ``;``, ``|`` (docs/logic.md, "Text form");
parentheses group. The
Unicode forms ``¬`` ``∨`` ``∪`` ``𝒰`` are read as ``!`` ``|`` ``|`` ``U``. ``true`` and ``false``
are read as the constants, but only as a whole formula: they are what progression returns.
"""

from __future__ import annotations

from dataclasses import dataclass

from fdo.logic.ttl.formula import (
    FALSE,
    TRUE,
    Formula,
    FormulaError,
    Literal,
    Reach,
    Until,
    choice,
    seq,
)

_SYMBOLS = {
    "!": "!",
    "¬": "!",
    "|": "|",
    "∨": "|",
    "∪": "|",
    ";": ";",
    "U": "U",
    "𝒰": "U",
    "(": "(",
    ")": ")",
}
_NAME_START = set("abcdefghijklmnopqrstuvwxyz_")
_NAME_PART = _NAME_START | set("0123456789")
_OPERAND = "a proposition, '!' or '('"
_LITERAL_OPERAND = "a literal (a proposition, its negation, or a parenthesised disjunction of them)"


@dataclass(frozen=True, slots=True)
class _Token:
    kind: str  # "name", one of _SYMBOLS' values, or "end"
    text: str
    position: int


def _tokenize(text: str) -> list[_Token]:
    tokens: list[_Token] = []
    i = 0
    while i < len(text):
        char = text[i]
        if char.isspace():
            i += 1
        elif char in _NAME_START:
            start = i
            while i < len(text) and text[i] in _NAME_PART:
                i += 1
            tokens.append(_Token("name", text[start:i], start))
        elif char in _SYMBOLS:
            tokens.append(_Token(_SYMBOLS[char], char, i))
            i += 1
        else:
            raise FormulaError(
                f"unexpected character {char!r}; expected {_OPERAND}, ';', '|' or 'U'", i, text
            )
    tokens.append(_Token("end", "", len(text)))
    return tokens


def _found(token: _Token) -> str:
    return "the end of the text" if token.kind == "end" else repr(token.text)


class _Group:
    """An open ``(``, or the whole text: the options and the steps of the current option read so
    far, and a left operand of ``U`` waiting for its right one."""

    __slots__ = ("open", "option_start", "options", "steps", "until")

    def __init__(self, open_position: int, option_start: int) -> None:
        self.open = open_position  # position of the '(', or -1 for the whole text
        self.option_start = option_start
        self.options: list[Formula] = []
        self.steps: list[Formula] = []
        self.until: Reach | None = None


class _Parser:
    """Operator precedence with an explicit stack of open groups instead of recursion, so that
    parentheses nest as deep as the text does; the formula built is capped by MAX_NESTING."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens = _tokenize(text)

    def error(self, message: str, position: int) -> FormulaError:
        return FormulaError(message, position, self.text)

    def parse(self) -> Formula:
        tokens = self.tokens
        if len(tokens) == 2 and tokens[0].kind == "name" and tokens[0].text in ("true", "false"):
            return TRUE if tokens[0].text == "true" else FALSE
        stack = [_Group(-1, 0)]
        i = 0
        while True:
            # an operand: a literal, or '(' opening a group
            token = tokens[i]
            i += 1
            if token.kind == "(":
                stack.append(_Group(token.position, tokens[i].position))
                continue
            if token.kind == "name":
                atom: Formula = Reach(self.literal(token, negated=False))
            elif token.kind == "!":
                name = tokens[i]
                i += 1
                if name.kind != "name":
                    raise self.error(
                        f"expected a proposition after '!', found {_found(name)}", name.position
                    )
                atom = Reach(self.literal(name, negated=True))
            elif token.kind == "U":
                raise self.error(
                    f"'U' is the until operator, not a proposition; expected {_OPERAND}",
                    token.position,
                )
            else:
                raise self.error(f"expected {_OPERAND}, found {_found(token)}", token.position)
            start = token.position
            # the atom is complete; closing groups makes their contents atoms of their parents
            while True:
                group = stack[-1]
                token = tokens[i]
                if group.until is not None:
                    if not isinstance(atom, Reach):
                        raise self.error(
                            f"the right operand of 'U' must be {_LITERAL_OPERAND}", start
                        )
                    atom = Until(group.until.goal, atom.goal)
                    group.until = None
                    if token.kind == "U":
                        raise self.error(
                            "'U' cannot be chained: its left operand would be an until, "
                            "not a literal",
                            token.position,
                        )
                elif token.kind == "U":
                    if not isinstance(atom, Reach):
                        raise self.error(
                            f"the left operand of 'U' must be {_LITERAL_OPERAND}", start
                        )
                    group.until = atom
                    i += 1
                    break
                group.steps.append(atom)
                i += 1
                if token.kind == ";":
                    break
                if token.kind == "|":
                    group.options.append(self.sequence(group))
                    group.steps = []
                    group.option_start = tokens[i].position
                    break
                if token.kind == ")" and len(stack) > 1:
                    stack.pop()
                    atom, start = self.close(group), group.open
                    continue
                if token.kind == "end" and len(stack) == 1:
                    return self.close(group)
                if token.kind == ")":
                    raise self.error("unbalanced ')': no '(' is open", token.position)
                if len(stack) > 1:
                    raise self.error(
                        f"expected ')' to close the '(' at position {group.open}, "
                        f"found {_found(token)}",
                        token.position,
                    )
                raise self.error(
                    f"expected ';', '|' or the end of the text, found {_found(token)}",
                    token.position,
                )

    def sequence(self, group: _Group) -> Formula:
        """The current option of ``group``; a too deep one is reported where it starts."""
        try:
            return seq(*group.steps)
        except FormulaError as error:
            raise self.error(error.message, group.option_start) from None

    def close(self, group: _Group) -> Formula:
        last = self.sequence(group)
        return choice(*group.options, last) if group.options else last

    def literal(self, token: _Token, negated: bool) -> Literal:
        if token.text in ("true", "false"):
            raise self.error(
                f"'{token.text}' is a constant and may only stand alone as a whole formula",
                token.position,
            )
        return Literal(token.text, negated)


def parse(text: str) -> Formula:
    """Parse a TTL formula, e.g. ``"(!a U (b | c)) ; e ; (!f U g)"``.

    Raises :class:`FormulaError` naming the position and what was expected, also for a formula
    whose sequences nest deeper than :data:`~fdo.logic.ttl.formula.MAX_NESTING` (parentheses alone
    may nest any depth: ``((a))`` is ``a``).
    """
    if not isinstance(text, str):
        raise TypeError(f"parse() needs a str, got {type(text).__name__}")
    return _Parser(text).parse()
