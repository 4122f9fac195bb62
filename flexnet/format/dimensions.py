"""Dimensional analysis of a mechanism file: every number has a dimension.

The rules
---------
- A quantity (``"47.5 mm"``) has the dimension of its unit.
- A bare number given as a whole value (a parameter ``Y1o: 0.05``, a field
  ``mass: 0.284``, ``--set Y1o=0.05``), or an expression without any
  parameter name (``"2*4400"``), is SI in the unit of wherever it is used:
  its dimension is unknown and inferred from its uses.  A bare value that
  replaces a parameter (``--set L=0.05``) keeps the dimension of the value
  it replaces (``L: 47.5 mm``: 0.05 m).
- Literal numbers inside an expression are dimensionless factors; a
  parameter name has the parameter's dimension.  Products add exponents,
  quotients subtract them, a power with a literal exponent scales them (a
  literal 0 in a sum takes the dimension of the other term),
  ``sqrt`` halves them; the two sides of ``+`` and ``-`` need the same
  dimension; a power with an exponent that is not a literal needs a
  dimensionless base and exponent.
- Every field expects a dimension (its SI unit, e.g. ``m`` for a length,
  ``N/m`` for a stiffness; directions are unchecked).

The unknown dimensions of the bare parameters are the solution of the
linear equations these rules give, in exact arithmetic: one exponent
vector over the SI base units per parameter (:class:`flexnet.format.units.Dimension`).
Definitions of parameters come first, then the uses in the order of the
file's fields, so an equation that contradicts what is already known is
reported where it is written, naming the parameters and both dimensions.
When one parameter given with units or as an expression is the cause (its
uses, without it, agree on another dimension), that parameter is reported
instead, once.  A parameter whose dimension no use constrains stays
unchecked SI.

Dimensions do not depend on values: :func:`analyse` is cached on the
description of the file (which value is a quantity, an expression or a bare
number), so a sweep checks once, not at every point.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction
from functools import lru_cache

from flexnet.errors import Problem
from flexnet.format.expressions import _CONSTANTS, ExpressionError, _eval, names_in, parse
from flexnet.format.units import DIMENSIONLESS, Dimension, Exponent, _exact, describe_unit

__all__ = ["Definition", "Use", "Analysis", "Rules", "analyse", "with_given", "expression_rules"]

#: Largest literal exponent that scales a dimension (beyond it the base must be dimensionless).
MAX_EXPONENT = 1000
#: Most parameters :func:`analyse` blames before it reports the rest where they are written.
MAX_BLAMED = 5

Form = Mapping[str, Exponent]
"""A dimension as exponents of parameter dimensions: ``{"E": 1, "L": -3}`` is dim(E)/dim(L)³."""


# ------------------------------------------------------------ expressions
@dataclass(frozen=True)
class Rules:
    """What an expression says about dimensions.

    ``form`` is its dimension as a :data:`Form`; ``same`` lists operand
    pairs that must have equal dimensions (``a + b``); ``dimensionless``
    lists operands that must be dimensionless, with the role they play.
    """

    form: tuple[tuple[str, Exponent], ...]
    same: tuple[tuple[str, tuple, str, tuple], ...] = ()
    dimensionless: tuple[tuple[str, tuple, str], ...] = ()


@lru_cache(maxsize=4096)
def expression_rules(text: str) -> Rules:
    """The dimensional :class:`Rules` of an expression (a whitelisted one; see
    :func:`flexnet.format.expressions.parse`).

    Examples
    --------
    >>> expression_rules("24*E/(1-nu**2)*I/L**3").form
    (('E', 1), ('I', 1), ('L', -3))
    >>> expression_rules("1-nu**2").same
    (('1', (), 'nu**2', (('nu', 2),)),)
    """
    walker = _Walker(text.strip())
    form = walker.walk(parse(text))
    return Rules(_key(form), tuple(walker.same), tuple(walker.dimensionless))


class _Walker:
    """Walks a whitelisted tree: the dimension of each node as a form, and
    the rules of its sums and powers."""

    def __init__(self, source: str):
        self.source = source
        self.same: list = []
        self.dimensionless: list = []

    def segment(self, node: ast.AST) -> str:
        return ast.get_source_segment(self.source, node) or ast.unparse(node)

    def walk(self, node: ast.AST) -> dict[str, Exponent]:
        if isinstance(node, ast.Expression):
            return self.walk(node.body)
        if isinstance(node, ast.Constant):
            return {}
        if isinstance(node, ast.Name):
            return {} if node.id in _CONSTANTS else {node.id: 1}
        if isinstance(node, ast.UnaryOp):
            return self.walk(node.operand)
        if isinstance(node, ast.Call):  # sqrt
            return _scaled(self.walk(node.args[0]), Fraction(1, 2))
        left, right = self.walk(node.left), self.walk(node.right)
        if isinstance(node.op, (ast.Add, ast.Sub)):
            if _is_zero(node.left) or _is_zero(node.right):  # 0 has every dimension
                return right if _is_zero(node.left) else left
            self.same.append((self.segment(node.left), _key(left), self.segment(node.right), _key(right)))
            return left
        if isinstance(node.op, ast.Mult):
            return _combined(left, right, 1)
        if isinstance(node.op, ast.Div):
            return _combined(left, right, -1)
        return self.power(node, left, right)

    def power(self, node: ast.BinOp, base: dict, exponent: dict) -> dict[str, Exponent]:
        """``base ** exponent``: scaled by a literal exponent, else both dimensionless."""
        literal = _literal_exponent(node.right) if base and not exponent else None
        if literal is not None:
            return _scaled(base, literal)
        whole = self.segment(node)
        if base:
            self.dimensionless.append((self.segment(node.left), _key(base), f"the base of `{whole}`"))
        if exponent:
            self.dimensionless.append(
                (self.segment(node.right), _key(exponent), f"the exponent of `{whole}`")
            )
        return {}


def _is_zero(node: ast.AST) -> bool:
    """A literal 0, possibly signed or times (over) something: adding it is
    dimensionally neutral."""
    while isinstance(node, ast.UnaryOp):
        node = node.operand
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult):
        return _is_zero(node.left) or _is_zero(node.right)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
        return _is_zero(node.left)
    return isinstance(node, ast.Constant) and not isinstance(node.value, bool) and node.value == 0


def _key(form: Mapping[str, Exponent]) -> tuple[tuple[str, Exponent], ...]:
    return tuple(sorted((n, c) for n, c in form.items() if c != 0))


def _scaled(form: Mapping[str, Exponent], factor: Exponent) -> dict[str, Exponent]:
    return {n: _exact(c * factor) for n, c in form.items()}


def _combined(a: Mapping[str, Exponent], b: Mapping[str, Exponent], sign: int) -> dict[str, Exponent]:
    out = dict(a)
    for n, c in b.items():
        out[n] = out.get(n, 0) + sign * c
    return {n: c for n, c in out.items() if c != 0}


def _literal_exponent(node: ast.AST) -> Exponent | None:
    """The exponent as an exact number when it is written with literals only
    (``3``, ``-3``, ``1/2``, ``0.5``) and is a simple ratio, else None."""
    if any(isinstance(n, ast.Name) and n.id not in _CONSTANTS for n in ast.walk(node)):
        return None
    try:
        value = _eval(node, {})
    except ExpressionError:
        return None
    exact = Fraction(value).limit_denominator(MAX_EXPONENT)
    if float(exact) != value or abs(exact) > MAX_EXPONENT:
        return None
    return _exact(exact)


# ------------------------------------------------------------ the file
@dataclass(frozen=True)
class Definition:
    """How a parameter's dimension is given.

    Exactly one of ``text`` (an expression over other parameters) and
    ``dimension`` (a quantity's, or one given on the command line) is set,
    or neither for a bare number.  ``origin`` says where a given dimension
    comes from, for messages ("declared as `47.5 mm`", "set to `50mm`");
    ``override`` marks a value that replaces the file's.
    """

    name: str
    path: str
    line: int | None = None
    text: str | None = None
    dimension: Dimension | None = None
    origin: str = ""
    override: bool = False


@dataclass(frozen=True)
class Use:
    """A field's value and the dimension the field expects (None: unchecked).

    ``text`` is the value as written (an expression or a quantity);
    ``dimension`` is set for a quantity; ``unit`` is the field's SI unit text.
    """

    path: str
    line: int | None
    text: str
    dimension: Dimension | None = None
    expected: Dimension | None = None
    unit: str = ""


@dataclass(frozen=True)
class Analysis:
    """Problems found (one per contradicting definition or field) and the
    dimension of each parameter (None where nothing constrains it)."""

    problems: tuple[Problem, ...]
    dimensions: Mapping[str, Dimension | None] = field(default_factory=dict)


def with_given(
    definitions: tuple[Definition, ...], given: Mapping[str, tuple[Dimension, str]]
) -> tuple[Definition, ...]:
    """``definitions`` with the parameters of ``given`` (name → dimension and
    where it comes from, such as "given by `--grid L=45mm:50mm:3`") replaced."""
    return tuple(
        replace(d, text=None, dimension=given[d.name][0], origin=given[d.name][1], override=True)
        if d.name in given
        else d
        for d in definitions
    )


@lru_cache(maxsize=64)
def analyse(definitions: tuple[Definition, ...], uses: tuple[Use, ...]) -> Analysis:
    """Check the dimensions of a file's parameters and fields.

    A contradiction is reported where it is written, unless a parameter is
    to blame: one given with units or as an expression (on the command line
    first, then in the file, later definitions before the earlier ones they
    use) whose uses, without it, agree on another dimension.  Then that
    parameter is reported, once: ``L: 50 kg`` used as a length is one
    problem, not one per use.

    Parameters
    ----------
    definitions
        The parameters, each after those it uses.
    uses
        The fields whose value is a quantity or an expression, in file order
        (bare numbers take the field's dimension and need no check).

    Returns
    -------
    Analysis
    """
    checker = _Checker.run(definitions, uses)
    blamed: list[Problem] = []
    while checker.problems and len(blamed) < MAX_BLAMED:
        culprit = _culprit(definitions, uses, checker)
        if culprit is None:
            break
        d, definitions, relaxed, inferred = culprit
        blamed.append(
            Problem(
                d.path, relaxed.contradicted(d, checker.dimension(checker.forms[d.name]), inferred), d.line
            )
        )
        checker = relaxed
    return Analysis((*blamed, *checker.problems), checker.parameter_dimensions())


def _culprit(definitions: tuple[Definition, ...], uses: tuple[Use, ...], checker: _Checker):
    """The given parameter whose removal leaves the fewest problems (fewer
    than now) and whose uses then fix its dimension, or None."""
    suspects = [d for d in reversed(definitions) if (d.dimension or d.text) and d.name in checker.involved]
    best = None
    for d in sorted(suspects, key=lambda d: not d.override):
        trial = tuple(replace(x, text=None, dimension=None) if x is d else x for x in definitions)
        relaxed = _Checker.run(trial, uses)
        inferred = relaxed.dimension(relaxed.forms[d.name])
        fewer = len(relaxed.problems) < len(best[2].problems if best else checker.problems)
        if inferred is not None and fewer:
            best = (d, trial, relaxed, inferred)
    return best


def _where(path: str, line: int | None) -> str:
    return f"`{path}`, line {line}" if line is not None else f"`{path}`"


class _Checker:
    """Gaussian elimination, exact, over the unknown exponent vectors.

    An affine form is ``(coefficients, constant)``: Σ c_u X_u + constant,
    with X_u the dimension (a vector over the SI base units) of unknown u
    and the constant a vector.  Every unknown that is a pivot is kept
    expressed in the free unknowns only (reduced row echelon form)."""

    def __init__(self):
        self.problems: list[Problem] = []
        self.labels: list[str] = []  # parameter name of each unknown
        self.pivots: dict[int, tuple[dict[int, Exponent], tuple]] = {}
        self.determined_by: dict[int, str] = {}  # unknown → the field that fixed it
        self.forms: dict[str, tuple[dict[int, Exponent], tuple]] = {}  # parameter → affine form
        self.definitions: dict[str, Definition] = {}
        self.current = ""
        #: Parameters named by a failed check, and those their definitions use.
        self.involved: set[str] = set()

    @classmethod
    def run(cls, definitions: tuple[Definition, ...], uses: tuple[Use, ...]) -> _Checker:
        checker = cls()
        for d in definitions:
            checker.define(d)
        for use in uses:
            checker.check_use(use)
        return checker

    # --- affine algebra -------------------------------------------------
    def unknown(self, label: str) -> tuple[dict[int, Exponent], tuple]:
        self.labels.append(label)
        return {len(self.labels) - 1: 1}, _ZERO

    def of_form(self, form) -> tuple[dict[int, Exponent], tuple]:
        coefficients: dict[int, Exponent] = {}
        constant = _ZERO
        for name, c in form:
            if name not in self.forms:  # an unknown name, reported by evaluation
                self.forms[name] = self.unknown(name)
            cs, k = self.forms[name]
            for u, d in cs.items():
                coefficients[u] = coefficients.get(u, 0) + c * d
            constant = _add(constant, k, c)
        return _clean(coefficients), constant

    def reduce(self, affine) -> tuple[dict[int, Exponent], tuple]:
        coefficients: dict[int, Exponent] = {}
        constant = affine[1]
        for u, c in affine[0].items():
            if u in self.pivots:
                cs, k = self.pivots[u]
                constant = _add(constant, k, c)
                for v, d in cs.items():
                    coefficients[v] = coefficients.get(v, 0) + c * d
            else:
                coefficients[u] = coefficients.get(u, 0) + c
        return _clean(coefficients), constant

    def dimension(self, affine) -> Dimension | None:
        coefficients, constant = self.reduce(affine)
        return None if coefficients else Dimension(constant)

    def equate(self, a, b) -> bool:
        """Add the equation a = b; False (and nothing added) if it contradicts the known ones."""
        coefficients, constant = self.reduce((_clean(_sub(a[0], b[0])), _add(a[1], b[1], -1)))
        if not coefficients:
            return not any(constant)
        u = max(coefficients)
        c = coefficients.pop(u)
        solved = (
            {v: _exact(Fraction(-d) / c) for v, d in coefficients.items()},
            _scale(constant, Fraction(-1) / c),
        )
        for w, (cs, k) in self.pivots.items():
            if u in cs:
                factor = cs.pop(u)
                for v, d in solved[0].items():
                    cs[v] = cs.get(v, 0) + factor * d
                self.pivots[w] = (_clean(cs), _add(k, solved[1], factor))
        self.pivots[u] = solved
        for w, (cs, _) in self.pivots.items():
            if not cs and w not in self.determined_by:
                self.determined_by[w] = self.current
        return True

    # --- the file ---------------------------------------------------------
    def define(self, d: Definition) -> None:
        self.definitions[d.name] = d
        self.current = _where(d.path, d.line)
        if d.dimension is not None:
            self.forms[d.name] = ({}, d.dimension.exponents)
            return
        rules = _rules(d.text)
        if rules is None or not names_in(d.text):
            self.forms[d.name] = self.unknown(d.name)  # bare: inferred from its uses
            return
        if self.check_rules(rules, d.text, d.path, d.line):
            self.forms[d.name] = self.of_form(rules.form)
        else:  # reported; its uses are not checked against a wrong dimension
            self.forms[d.name] = self.unknown(d.name)

    def check_use(self, use: Use) -> None:
        self.current = _where(use.path, use.line)
        if use.dimension is not None:
            if use.expected is not None and use.dimension != use.expected:
                self.report(
                    use.path,
                    use.line,
                    f"`{use.text.strip()}` is {use.dimension.describe()} "
                    f"but the field expects {describe_unit(use.unit)}",
                )
            return
        rules = _rules(use.text)
        if rules is None or not self.check_rules(rules, use.text, use.path, use.line):
            return
        if use.expected is None or not names_in(use.text):
            return  # unchecked, or a bare number written as an expression
        value = self.of_form(rules.form)
        if self.equate(value, ({}, use.expected.exponents)):
            return
        self.report(use.path, use.line, self.mismatch(use.text.strip(), rules, value, use.unit), use.text)

    def check_rules(self, rules: Rules, text: str, path: str, line: int | None) -> bool:
        """The sums and powers inside an expression; False after a report."""
        for a_text, a, b_text, b in rules.same:
            fa, fb = self.of_form(a), self.of_form(b)
            if not self.equate(fa, fb):
                da, db = self.dimension(fa), self.dimension(fb)
                if da is not None and db is not None:
                    detail = f"`{a_text}` is {da.describe()} but `{b_text}` is {db.describe()}"
                else:
                    detail = f"`{a_text}` and `{b_text}` cannot have the same dimension"
                self.report(
                    path,
                    line,
                    f"`{text.strip()}` adds or subtracts different dimensions: {detail}"
                    + self.parameters_in(text),
                    text,
                )
                return False
        for part, form, role in rules.dimensionless:
            value = self.of_form(form)
            if not self.equate(value, ({}, _ZERO)):
                self.report(
                    path,
                    line,
                    f"`{part}`, {role}, must be dimensionless but is {self.dimension(value).describe()}"
                    + self.parameters_in(text),
                    text,
                )
                return False
        return True

    def mismatch(self, text: str, rules: Rules, value, unit: str) -> str:
        """``text``, of affine dimension ``value``, in a field of SI unit ``unit``."""
        expects = describe_unit(unit)
        actual = self.dimension(value)
        names = [n for n, _ in rules.form]
        if len(names) == 1 and text == names[0] and names[0] in self.definitions:
            origin = self.origin(text)
            return (
                f"parameter `{text}` is {actual.describe()}{origin}{',' if origin else ''} "
                f"but the field expects {expects}"
            )
        return f"`{text}` is {actual.describe()} but the field expects {expects}" + self.parameters_in(text)

    def parameters_in(self, text: str) -> str:
        """``; `L` is a length (m), declared as ...`` for the parameters of
        ``text`` whose dimension is known."""
        parts = []
        for name in sorted(names_in(text)):
            if name in self.definitions:
                known = self.dimension(self.forms[name])
                if known is not None:
                    parts.append(f"`{name}` is {known.describe()}{self.origin(name)}")
        return f" ({'; '.join(parts)})" if parts else ""

    def origin(self, name: str) -> str:
        d = self.definitions[name]
        if d.dimension is not None:
            line = f" on line {d.line}" if d.line is not None and not d.override else ""
            return f", {d.origin}{line}" if d.origin else ""
        if d.text is not None and names_in(d.text):
            return f", by its definition `{d.text.strip()}`"
        unknowns = list(self.forms[name][0])
        if len(unknowns) == 1 and unknowns[0] in self.determined_by:
            return f", inferred from {self.determined_by[unknowns[0]]}"
        return ""

    def report(self, path: str, line: int | None, message: str, text: str | None = None) -> None:
        self.problems.append(Problem(path, message, line))
        stack = list(names_in(text)) if text else []
        while stack:
            name = stack.pop()
            if name not in self.involved:
                self.involved.add(name)
                d = self.definitions.get(name)
                stack.extend(names_in(d.text) if d is not None and d.text else ())

    def contradicted(self, d: Definition, given: Dimension | None, inferred: Dimension) -> str:
        """The message for definition ``d`` (of dimension ``given`` where known),
        whose uses agree on ``inferred`` instead."""
        unknowns = list(self.forms[d.name][0])
        where = self.determined_by.get(unknowns[0]) if len(unknowns) == 1 else None
        origin = d.origin or f"by its definition `{d.text.strip()}`"
        return (
            f"parameter `{d.name}`{f' is {given.describe()},' if given else ','} {origin}, "
            f"but its uses make it {inferred.describe()}" + (f" (inferred from {where})" if where else "")
        )

    def parameter_dimensions(self) -> dict[str, Dimension | None]:
        return {name: self.dimension(self.forms[name]) for name in self.definitions}


def _rules(text: str | None) -> Rules | None:
    if text is None:
        return None
    try:
        return expression_rules(text)
    except ExpressionError:  # reported by evaluation
        return None


_ZERO = DIMENSIONLESS.exponents


def _add(a: tuple, b: tuple, factor: Exponent = 1) -> tuple:
    return tuple(_exact(x + factor * y) for x, y in zip(a, b)) if any(b) and factor else a


def _scale(a: tuple, factor: Exponent) -> tuple:
    return tuple(_exact(x * factor) for x in a)


def _sub(a: Mapping[int, Exponent], b: Mapping[int, Exponent]) -> dict[int, Exponent]:
    out = dict(a)
    for u, c in b.items():
        out[u] = out.get(u, 0) - c
    return out


def _clean(coefficients: dict[int, Exponent]) -> dict[int, Exponent]:
    return {u: _exact(c) for u, c in coefficients.items() if c != 0}
