"""Boolean composition of constraints, parsed from text by a small recursive-descent parser.

Grammar (keywords are lower case; precedence ``not`` > ``and`` > ``or``)::

    expression := or_expr END
    or_expr    := and_expr ("or" and_expr)*
    and_expr   := not_expr ("and" not_expr)*
    not_expr   := "not" not_expr | atom
    atom       := IDENTIFIER | "(" or_expr ")"
    IDENTIFIER := [A-Za-z0-9_]+  (not a keyword; all-digit ids such as cairo-lfd's "1" allowed)

The text is only ever tokenised and parsed: nothing is evaluated by Python (no ``eval``), so
``__import__('os')`` is rejected at the first character the tokeniser does not know. The parser
recurses once per ``not`` and per ``(``, so both the text (:data:`MAX_EXPRESSION_LENGTH`) and the
nesting (:data:`MAX_EXPRESSION_DEPTH`) are bounded: ``not not … x`` ten thousand times is a
:class:`ExpressionSyntaxError` at the offending character, not a ``RecursionError``.
"""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.errors import ConstraintError
from arc_editor.validation import describe

KEYWORDS = ("and", "or", "not")
MAX_EXPRESSION_LENGTH = 10_000
"""Longest expression text accepted (characters); real ones are a few dozen."""
MAX_EXPRESSION_DEPTH = 100
"""Deepest nesting of ``not`` and parentheses accepted (the tree's methods recurse too)."""
_TOKEN = re.compile(r"\s*(?:(?P<word>[A-Za-z0-9_]+)|(?P<punct>[()]))")


class ExpressionSyntaxError(ConstraintError):
    """Unparsable expression text; ``position`` is the 0-based character offset of the problem."""

    def __init__(self, text: str, position: int, expected: str, field: str = "expression") -> None:
        self.text = text
        self.position = position
        shown = (
            text if len(text) <= 80 else "..." + text[max(0, position - 30) : position + 30] + "..."
        )
        pointer = f"{shown!r} at character {position}"
        super().__init__(None, field, f"{expected} ({pointer})")


class Token(NamedTuple):
    kind: str  # "id", "and", "or", "not", "(", ")", "end"
    text: str
    position: int


def tokenize(text: str) -> list[Token]:
    """Split ``text`` into tokens, failing at the first character that starts no token."""
    tokens: list[Token] = []
    index = 0
    while True:
        while index < len(text) and text[index].isspace():
            index += 1
        if index == len(text):
            tokens.append(Token("end", "", index))
            return tokens
        match = _TOKEN.match(text, index)
        if match is None:
            raise ExpressionSyntaxError(
                text, index, f"an identifier, and, or, not or a parenthesis, not {text[index]!r}"
            )
        start = match.start("word") if match.group("word") else match.start("punct")
        word = match.group("word") or match.group("punct")
        kind = word if word in (*KEYWORDS, "(", ")") else "id"
        tokens.append(Token(kind, word, start))
        index = match.end()


# --------------------------------------------------------------------------- the tree


class Expression(ABC):
    """A node of the Boolean expression tree."""

    @abstractmethod
    def evaluate(self, truth: Mapping[str, ArrayLike]) -> NDArray[np.bool_]:
        """Combine per-id Boolean arrays (N,) — every id of :meth:`ids` must be in ``truth``."""

    @abstractmethod
    def ids(self) -> frozenset[str]:
        """Every constraint id the expression mentions."""

    @abstractmethod
    def to_text(self) -> str:
        """Text that parses back to an equal tree (fully parenthesised where needed)."""

    def __str__(self) -> str:
        return self.to_text()


@dataclass(frozen=True)
class Identifier(Expression):
    name: str

    def evaluate(self, truth: Mapping[str, ArrayLike]) -> NDArray[np.bool_]:
        if self.name not in truth:
            raise KeyError(f"no truth values for constraint {self.name!r}")
        return np.asarray(truth[self.name], dtype=bool)

    def ids(self) -> frozenset[str]:
        return frozenset({self.name})

    def to_text(self) -> str:
        return self.name


@dataclass(frozen=True)
class Not(Expression):
    operand: Expression

    def evaluate(self, truth: Mapping[str, ArrayLike]) -> NDArray[np.bool_]:
        return ~self.operand.evaluate(truth)

    def ids(self) -> frozenset[str]:
        return self.operand.ids()

    def to_text(self) -> str:
        inner = self.operand.to_text()
        return f"not {inner}" if isinstance(self.operand, Identifier | Not) else f"not ({inner})"


@dataclass(frozen=True)
class And(Expression):
    operands: tuple[Expression, ...]

    def evaluate(self, truth: Mapping[str, ArrayLike]) -> NDArray[np.bool_]:
        result = self.operands[0].evaluate(truth)
        for operand in self.operands[1:]:
            result = result & operand.evaluate(truth)
        return result

    def ids(self) -> frozenset[str]:
        return frozenset().union(*(operand.ids() for operand in self.operands))

    def to_text(self) -> str:
        return " and ".join(
            f"({op.to_text()})" if isinstance(op, Or) else op.to_text() for op in self.operands
        )


@dataclass(frozen=True)
class Or(Expression):
    operands: tuple[Expression, ...]

    def evaluate(self, truth: Mapping[str, ArrayLike]) -> NDArray[np.bool_]:
        result = self.operands[0].evaluate(truth)
        for operand in self.operands[1:]:
            result = result | operand.evaluate(truth)
        return result

    def ids(self) -> frozenset[str]:
        return frozenset().union(*(operand.ids() for operand in self.operands))

    def to_text(self) -> str:
        return " or ".join(op.to_text() for op in self.operands)


# --------------------------------------------------------------------------- the parser


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens = tokenize(text)
        self.index = 0
        self.depth = 0

    def enter(self) -> None:
        """One more level of ``not`` or ``(``; refused beyond :data:`MAX_EXPRESSION_DEPTH`."""
        self.depth += 1
        if self.depth > MAX_EXPRESSION_DEPTH:
            raise ExpressionSyntaxError(
                self.text,
                self.current.position,
                f"at most {MAX_EXPRESSION_DEPTH} nested 'not's and parentheses",
            )

    @property
    def current(self) -> Token:
        return self.tokens[self.index]

    def error(self, expected: str) -> ExpressionSyntaxError:
        token = self.current
        found = "the end of the text" if token.kind == "end" else repr(token.text)
        return ExpressionSyntaxError(self.text, token.position, f"{expected}, found {found}")

    def parse(self) -> Expression:
        tree = self.or_expr()
        if self.current.kind != "end":
            raise self.error("and, or or the end of the expression")
        return tree

    def or_expr(self) -> Expression:
        operands = [self.and_expr()]
        while self.current.kind == "or":
            self.index += 1
            operands.append(self.and_expr())
        return operands[0] if len(operands) == 1 else Or(tuple(operands))

    def and_expr(self) -> Expression:
        operands = [self.not_expr()]
        while self.current.kind == "and":
            self.index += 1
            operands.append(self.not_expr())
        return operands[0] if len(operands) == 1 else And(tuple(operands))

    def not_expr(self) -> Expression:
        if self.current.kind == "not":
            self.enter()
            self.index += 1
            operand = self.not_expr()
            self.depth -= 1
            return Not(operand)
        return self.atom()

    def atom(self) -> Expression:
        token = self.current
        if token.kind == "id":
            self.index += 1
            return Identifier(token.text)
        if token.kind == "(":
            self.enter()
            self.index += 1
            inner = self.or_expr()
            if self.current.kind != ")":
                raise self.error(f"')' closing the '(' at character {token.position}")
            self.index += 1
            self.depth -= 1
            return inner
        raise self.error("a constraint id, 'not' or '('")


def parse_expression(text: str) -> Expression:
    """Parse ``text`` into an :class:`Expression` tree.

    Raises:
        ExpressionSyntaxError: with the character position of the first problem.
    """
    if not isinstance(text, str):
        raise ConstraintError(None, "expression", f"a string (got {describe(text)})")
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise ExpressionSyntaxError(
            text,
            MAX_EXPRESSION_LENGTH,
            f"an expression of at most {MAX_EXPRESSION_LENGTH} characters (got {len(text)})",
        )
    return _Parser(text).parse()
