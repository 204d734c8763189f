"""Parser for the text form of TTL formulas.

Precedence, tightest first: ``!``, ``U``, ``;``, ``|`` (semantics.md); parentheses group. The
Unicode forms ``¬`` ``∨`` ``∪`` ``𝒰`` are read as ``!`` ``|`` ``|`` ``U``. ``true`` and ``false``
are read as the constants, but only as a whole formula: they are what progression returns.
"""

from __future__ import annotations

from dataclasses import dataclass

from fdo.logic.formula import (
    FALSE,
    TRUE,
    Formula,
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


class FormulaError(ValueError):
    """A formula text that does not parse. ``position`` is a 0-based index into ``text``."""

    def __init__(self, message: str, position: int, text: str) -> None:
        super().__init__(f"{message} (at position {position})")
        self.position = position
        self.text = text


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


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens = _tokenize(text)
        self.index = 0

    @property
    def token(self) -> _Token:
        return self.tokens[self.index]

    def error(self, message: str, position: int) -> FormulaError:
        return FormulaError(message, position, self.text)

    def advance(self) -> _Token:
        token = self.token
        self.index += 1
        return token

    def parse(self) -> Formula:
        names = [t for t in self.tokens if t.kind == "name"]
        if len(self.tokens) == 2 and names and names[0].text in ("true", "false"):
            return TRUE if names[0].text == "true" else FALSE
        formula = self.choice()
        if self.token.kind != "end":
            if self.token.kind == ")":
                raise self.error("unbalanced ')': no '(' is open", self.token.position)
            raise self.error(
                f"expected ';', '|' or the end of the text, found {_found(self.token)}",
                self.token.position,
            )
        return formula

    def choice(self) -> Formula:
        options = [self.sequence()]
        while self.token.kind == "|":
            self.advance()
            options.append(self.sequence())
        return choice(*options)

    def sequence(self) -> Formula:
        steps = [self.until()]
        while self.token.kind == ";":
            self.advance()
            steps.append(self.until())
        return seq(*steps)

    def until(self) -> Formula:
        start = self.token.position
        left = self.unary()
        if self.token.kind != "U":
            return left
        if not isinstance(left, Reach):
            raise self.error(f"the left operand of 'U' must be {_LITERAL_OPERAND}", start)
        self.advance()
        start = self.token.position
        right = self.unary()
        if not isinstance(right, Reach):
            raise self.error(f"the right operand of 'U' must be {_LITERAL_OPERAND}", start)
        if self.token.kind == "U":
            raise self.error(
                "'U' cannot be chained: its left operand would be an until, not a literal",
                self.token.position,
            )
        return Until(left.goal, right.goal)

    def unary(self) -> Formula:
        token = self.advance()
        if token.kind == "name":
            return Reach(self.literal(token, negated=False))
        if token.kind == "!":
            name = self.advance()
            if name.kind != "name":
                raise self.error(
                    f"expected a proposition after '!', found {_found(name)}", name.position
                )
            return Reach(self.literal(name, negated=True))
        if token.kind == "(":
            inner = self.choice()
            if self.token.kind != ")":
                raise self.error(
                    f"expected ')' to close the '(' at position {token.position}, "
                    f"found {_found(self.token)}",
                    self.token.position,
                )
            self.advance()
            return inner
        if token.kind == "U":
            raise self.error(
                f"'U' is the until operator, not a proposition; expected {_OPERAND}",
                token.position,
            )
        raise self.error(f"expected {_OPERAND}, found {_found(token)}", token.position)

    def literal(self, token: _Token, negated: bool) -> Literal:
        if token.text in ("true", "false"):
            raise self.error(
                f"'{token.text}' is a constant and may only stand alone as a whole formula",
                token.position,
            )
        return Literal(token.text, negated)


def parse(text: str) -> Formula:
    """Parse a TTL formula, e.g. ``"(!a U (b | c)) ; e ; (!f U g)"``.

    Raises :class:`FormulaError` naming the position and what was expected.
    """
    if not isinstance(text, str):
        raise TypeError(f"parse() needs a str, got {type(text).__name__}")
    return _Parser(text).parse()
