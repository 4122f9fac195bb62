"""Safe arithmetic over named parameters, and quantities with units.

Numeric fields of a mechanism file may be numbers, arithmetic expressions
over parameters (``"0.018*(1+dm23)"``), or quantities with units
(``"47.5 mm"``, converted to SI by :func:`flexnet.format.units.unit_si`).
Expressions are parsed with :mod:`ast` and evaluated by walking a whitelist
of node types: ``+ - * / **``, parentheses, unary minus, the constant ``pi``
and the function ``sqrt``.  Nothing is ever passed to :func:`eval`.  Their
dimensions are checked by :mod:`flexnet.format.dimensions`.
"""

from __future__ import annotations

import ast
import math
import operator
import re
from collections.abc import Mapping
from functools import lru_cache

import numpy as np

from flexnet.format.units import Dimension, UnitError, describe_unit, unit_si

__all__ = [
    "ExpressionError",
    "match_quantity",
    "MAX_MAGNITUDE",
    "evaluate",
    "evaluate_array",
    "names_in",
    "parse",
    "quantity",
]

#: Largest magnitude accepted for any evaluated number (SI units).  Nothing in
#: a flexure mechanism comes near it; reaching it signals a typo or an attack.
MAX_MAGNITUDE = 1e30
#: Longest expression accepted, in characters.
MAX_LENGTH = 500

_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_FUNCTIONS = {"sqrt": math.sqrt}
_CONSTANTS = {"pi": math.pi}

# "<number> <unit>" such as "47.5 mm", "6.9e10 Pa", "4.4 kN/m".
_QUANTITY = re.compile(
    r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z\u00b5\u03bc][\w/*^ .\u00b5\u03bc-]*)\s*$"
)


def match_quantity(text: str) -> re.Match | None:
    """Match ``"<number> <unit>"``; texts longer than :data:`MAX_LENGTH` never
    match (they are refused as expressions), which also keeps the regular
    expression's backtracking bounded."""
    return None if len(text) > MAX_LENGTH else _QUANTITY.match(text)


class ExpressionError(ValueError):
    """An expression is malformed, uses something outside the whitelist,
    names an unknown parameter, or evaluates to a non-physical value."""


def _check_node(node: ast.AST) -> None:
    """Raise ExpressionError unless every node of the tree is whitelisted."""
    for sub in ast.walk(node):
        if isinstance(sub, (ast.Expression, ast.Load)):
            continue
        if isinstance(sub, ast.BinOp) and type(sub.op) in _BINARY:
            continue
        if isinstance(sub, ast.UnaryOp) and type(sub.op) in _UNARY:
            continue
        if isinstance(sub, tuple(_BINARY)) or isinstance(sub, tuple(_UNARY)):
            continue
        if isinstance(sub, ast.Constant):
            if isinstance(sub.value, bool) or not isinstance(sub.value, (int, float)):
                raise ExpressionError(f"only numbers are allowed, not {sub.value!r}")
            continue
        if isinstance(sub, ast.Name):
            continue
        if isinstance(sub, ast.Call):
            if not (isinstance(sub.func, ast.Name) and sub.func.id in _FUNCTIONS):
                raise ExpressionError("only sqrt(...) may be called")
            if len(sub.args) != 1 or sub.keywords:
                raise ExpressionError("sqrt takes exactly one argument")
            continue
        raise ExpressionError(
            f"`{ast.unparse(sub)}` is not allowed "
            "(use numbers, parameter names, + - * / **, parentheses, pi and sqrt)"
        )


@lru_cache(maxsize=4096)
def parse(text: str) -> ast.Expression:
    """Parse and whitelist-check an expression.

    Raises
    ------
    ExpressionError
        On a syntax error or a construct outside the whitelist.
    """
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"cannot parse `{text}`: {exc.msg}") from None
    _check_node(tree)
    return tree


def names_in(text: str | float | int) -> set[str]:
    """Parameter names an expression refers to (empty for numbers and quantities)."""
    if not isinstance(text, str):
        return set()
    return set(_names_in_text(text))


@lru_cache(maxsize=4096)
def _names_in_text(text: str) -> frozenset[str]:
    if _quantity_match(text):
        return frozenset()
    tree = parse(text)
    called = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call)}  # the whitelist: sqrt(...)
    return frozenset(
        {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and n.id not in called} - set(_CONSTANTS)
    )


def _as_float(value: int | float) -> float:
    try:
        return float(value)
    except OverflowError:
        raise ExpressionError("the value is too large to be physical") from None


def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise ExpressionError("the value is not finite")
    if abs(value) > MAX_MAGNITUDE:
        raise ExpressionError(f"the value {value:.3g} is too large to be physical")
    return value


def _eval(node: ast.AST, names: Mapping[str, float], array: bool = False):
    """Evaluate a whitelisted tree.  With ``array`` the names hold numpy arrays
    and the operators broadcast; finiteness is then checked on the result."""
    if isinstance(node, ast.Expression):
        return _eval(node.body, names, array)
    if isinstance(node, ast.Constant):
        return _finite(_as_float(node.value))
    if isinstance(node, ast.Name):
        if node.id in names:
            return names[node.id] if array else float(names[node.id])
        if node.id in _CONSTANTS:
            return _CONSTANTS[node.id]
        known = ", ".join(sorted(names)) or "none declared"
        raise ExpressionError(f"unknown name `{node.id}` (parameters: {known})")
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)](_eval(node.operand, names, array))
    if isinstance(node, ast.BinOp):
        left, right = _eval(node.left, names, array), _eval(node.right, names, array)
        if array:
            return _BINARY[type(node.op)](left, right)
        try:
            return _finite(_BINARY[type(node.op)](left, right))
        except ZeroDivisionError:
            raise ExpressionError("division by zero") from None
        except OverflowError:
            raise ExpressionError("the value is too large to be physical") from None
        except TypeError:  # complex result of a negative base to a fractional power
            raise ExpressionError("the value is not a real number") from None
    # the whitelist leaves one kind of node: a call of sqrt with one argument
    arg = _eval(node.args[0], names, array)
    if array:
        return np.sqrt(arg)
    try:
        return _FUNCTIONS[node.func.id](arg)
    except ValueError:
        raise ExpressionError(f"sqrt of a negative number ({arg:g})") from None


@lru_cache(maxsize=4096)
def quantity(text: str) -> tuple[float, Dimension] | None:
    """A quantity ``"<number> <unit>"`` in SI: its value and dimension; None
    when ``text`` is not a quantity (a number or an expression).

    Examples
    --------
    >>> value, dimension = quantity("47.5 mm")
    >>> value, dimension.describe()
    (0.0475, 'a length (m)')

    Raises
    ------
    ExpressionError
        For a unit pint does not know or flexnet cannot use.
    """
    match = _quantity_match(text)
    if match is None:
        return None
    number, unit = match.group(1), match.group(2).strip()
    try:
        factor, dimension = unit_si(unit)
    except UnitError as exc:
        raise ExpressionError(str(exc)) from None
    return _finite(_as_float(float(number) * factor)), dimension


def evaluate(
    value: str | float | int, names: Mapping[str, float] | None = None, unit: str | None = None
) -> float:
    """Evaluate a number, an expression over ``names`` or a quantity, in SI.

    Parameters
    ----------
    value
        A number, an expression such as ``"24*E/(1-nu**2)*I/L**3"`` or a
        quantity such as ``"47.5 mm"``.
    names
        Parameter values [SI] the expression may refer to.
    unit
        The SI unit the field expects (``"kg"``, ``"m"``, ``"N/m"``); a
        quantity with another dimension is rejected.  ``None`` skips the check.

    Returns
    -------
    float
        The value in SI units.

    Examples
    --------
    >>> evaluate("0.018*(1+dm23)", {"dm23": 0.05})
    0.0189
    >>> evaluate("47.5 mm", unit="m")
    0.0475
    """
    if isinstance(value, bool):
        raise ExpressionError("expected a number, not a boolean")
    if isinstance(value, (int, float)):
        return _finite(_as_float(value))
    if not isinstance(value, str):
        raise ExpressionError(f"expected a number or an expression, not {type(value).__name__}")
    given = quantity(value)
    if given is None:
        return _finite(_eval(parse(value), names or {}))
    result, dimension = given
    if unit is not None and dimension != Dimension.of(unit):
        raise ExpressionError(f"`{value.strip()}` is {dimension.describe()}, expected {describe_unit(unit)}")
    return result


@lru_cache(maxsize=4096)
def _quantity_match(text: str) -> re.Match | None:
    """The quantity match of ``text``, unless it is a valid expression
    (``"2e-3*L"`` also matches the quantity pattern, as ``2 e-3*L``)."""
    match = match_quantity(text)
    if match is None:
        return None
    try:
        parse(text)
    except ExpressionError:
        return match
    return None


def evaluate_array(
    value: str | float | int, names: Mapping[str, np.ndarray], unit: str | None = None
) -> np.ndarray:
    """:func:`evaluate` over arrays of parameter values (for batched sweeps).

    Raises
    ------
    ExpressionError
        If any result is not finite or exceeds :data:`MAX_MAGNITUDE`.
    """
    if isinstance(value, str) and quantity(value) is None:
        with np.errstate(all="ignore"):
            result = np.asarray(_eval(parse(value), names, array=True), float)
        if not np.all(np.isfinite(result)) or np.any(np.abs(result) > MAX_MAGNITUDE):
            raise ExpressionError(f"`{value}` is not finite or too large for some parameter values")
        return result
    return np.asarray(evaluate(value, {}, unit))
