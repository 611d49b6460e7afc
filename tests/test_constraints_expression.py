"""The Boolean expression parser: precedence, evaluation, errors with positions, no eval."""

from __future__ import annotations

import builtins

import numpy as np
import pytest

from arc_editor.constraints import (
    And,
    ExpressionSyntaxError,
    Identifier,
    Not,
    Or,
    parse_expression,
)
from arc_editor.errors import ConstraintError

TRUTH = {
    "a": np.array([True, True, True, True, False, False, False, False]),
    "b": np.array([True, True, False, False, True, True, False, False]),
    "c": np.array([True, False, True, False, True, False, True, False]),
}


def test_precedence_not_and_or() -> None:
    tree = parse_expression("a or not b and c")
    assert tree == Or((Identifier("a"), And((Not(Identifier("b")), Identifier("c")))))
    a, b, c = TRUTH["a"], TRUTH["b"], TRUTH["c"]
    np.testing.assert_array_equal(tree.evaluate(TRUTH), a | (~b & c))
    grouped = parse_expression("(a or not b) and c")
    np.testing.assert_array_equal(grouped.evaluate(TRUTH), (a | ~b) & c)
    np.testing.assert_array_equal(parse_expression("not not a").evaluate(TRUTH), a)
    np.testing.assert_array_equal(parse_expression("not (a and b)").evaluate(TRUTH), ~(a & b))


def test_ids_and_text_round_trip() -> None:
    text = "upright and (over_bowl or not low) and 1"
    tree = parse_expression(text)
    assert tree.ids() == {"upright", "over_bowl", "low", "1"}
    for source in [text, "a or b and c", "not (a or b)", "((a))", "not not a", "a and b or c"]:
        parsed = parse_expression(source)
        assert parse_expression(parsed.to_text()) == parsed


@pytest.mark.parametrize(
    ("text", "position"),
    [
        ("upright and (over_bowl or", 25),
        ("upright and (over_bowl or low", 29),
        ("a and", 5),
        ("", 0),
        ("a b", 2),
        ("(a))", 3),
        ("a & b", 2),
        ("and a", 0),
        ("a or ()", 6),
        ("__import__('os')", 11),
    ],
)
def test_errors_point_at_the_problem(text: str, position: int) -> None:
    with pytest.raises(ExpressionSyntaxError) as info:
        parse_expression(text)
    assert info.value.position == position
    assert isinstance(info.value, ConstraintError)
    assert f"at character {position}" in str(info.value)


def test_never_evaluates_python(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("eval/exec must never be called")

    monkeypatch.setattr(builtins, "eval", forbidden)
    monkeypatch.setattr(builtins, "exec", forbidden)
    with pytest.raises(ExpressionSyntaxError, match='not "\'"'):
        parse_expression("__import__('os').system('true')")
    assert parse_expression("__import__") == Identifier("__import__")


def test_unknown_id_at_evaluation() -> None:
    with pytest.raises(KeyError, match="missing"):
        parse_expression("a and missing").evaluate(TRUTH)


def test_not_a_string() -> None:
    with pytest.raises(ConstraintError, match="a string"):
        parse_expression(3)  # type: ignore[arg-type]
