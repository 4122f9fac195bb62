"""Closed-form linear model: the elimination and linearization of
:mod:`flexnet.model.linear` carried out symbolically with sympy.

The numeric model is M = Cᵀ diag(m) C, K = Cᵀ (∇²V + Σ λₑ ∇²gₑ) C, Q = Cᵀ f,
c = eᵀ C (docs/theory.md, section 5).  Here every ingredient is a sympy expression in
parameters the user names:

* the mass mₛ [kg] of each stage,
* the stiffness kₑ [N/m] of each element (parallelogram or spring),
* the beam length Lₑ [m] of each parallelogram (only in the load term),
* the coupling aₑ = (6/5) tₑ/Lₑ [-] of each parallelogram, through which the
  operating point enters the linearized arc-length relation (eq. 4):
  δ(d·r) = -aₑ δt, i.e. the constraint row is (d + aₑ n)ᵀ,
* the constraint force λₑ [N] of each parallelogram (the multiplier of
  :mod:`flexnet.model.statics`), through which the load-stiffening term
  λₑ (6/5)/Lₑ n nᵀ enters K.

The operating point itself is not solved symbolically (the statics is
nonlinear); the closed form is valid at every operating point whose couplings
and constraint forces it can represent.  By default (``"auto"``) the builder
reads the loaded mechanism's operating point and

* uses one coupling symbol ``a`` with each flexure's sign when every
  parallelogram deflects by the same |t|/L (SR4DOF: |t| = Y1o/2, a = 0.6·Y1o,
  eq. 6), and one symbol per flexure otherwise;
* keeps a symbol λₑ only for the flexures whose constraint force is not zero
  there (in SR4DOF every λₑ = 0, which is why eq. (5) has no load term), and
  none when the file sets ``geometric_stiffness: false``.

:meth:`SymbolicModel.values` checks these choices again for any mechanism it
is asked to evaluate, so a closed form built where λ = 0 refuses to stand in
for an operating point where it is not.

Examples
--------
>>> import flexnet
>>> from flexnet.checks.symbolic import symbolic_model
>>> model = symbolic_model(flexnet.load("mechanisms/sr4dof.yaml"))
>>> model.independent
['1.x', '1.y', '2.y', '3.y']
>>> model.inputs["P"].T
Matrix([[1, a, -2*a, 0]])
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from flexnet.errors import ModelError
from flexnet.model.elements import ARC_LENGTH_COEFFICIENT, Element, registry
from flexnet.model.graph import AXES, coordinate_name
from flexnet.model.linear import LinearModel

__all__ = ["SymbolicModel", "symbolic_model", "COUPLING_MODES", "AXIAL_FORCE_MODES", "BEAM_MASS_MODES"]

#: Ways to choose the coupling aₑ of each parallelogram.
COUPLING_MODES = ("auto", "shared", "per-flexure", "deflections")
#: Ways to treat the constraint forces λₑ.
AXIAL_FORCE_MODES = ("auto", "symbols", "none")
#: Ways to treat the beams' own mass μₑ.
BEAM_MASS_MODES = ("auto", "symbols", "none")

#: 2·(3/5) = 6/5, exact: the slope factor of the linearized arc-length law.
_SLOPE = 2 * sp.nsimplify(ARC_LENGTH_COEFFICIENT)
#: Relative agreement of |tₑ|/Lₑ below which flexures share one coupling symbol,
#: and of λₑ (against the largest kₑLₑ) below which a constraint force is zero.
#: The statics solves to a scaled residual of 1e-9 (flexnet.model.statics).
OPERATING_POINT_TOLERANCE = 1e-9
#: Relative agreement required of masses, stiffnesses and lengths (they are
#: evaluated from the same file, so only roundoff separates them).
PARAMETER_TOLERANCE = 1e-12


@dataclass
class SymbolicModel:
    """Closed-form M z̈ + K z = Σ Qᵢ uᵢ, yⱼ = cⱼ z over the independent coordinates.

    Attributes
    ----------
    M, K
        Mass [kg] and stiffness [N/m] matrices (sympy, independent × independent).
    C
        Velocity map q̇ = C ż (sympy, coordinates × independent) [-].
    inputs
        Input name → generalized force column Q per newton [-].
    outputs
        Output name → row c over the independent coordinates [-].
    coordinates, independent
        All coordinate names and the independent ones (order of M and K).
    masses, stiffnesses, lengths, couplings, axial_forces, deflections, beam_masses
        The expression used for each stage mass [kg], element stiffness
        [N/m], parallelogram length [m], coupling aₑ [-], constraint force
        λₑ [N] (0 where it was dropped), with ``couplings="deflections"``
        transverse deflection tₑ [m], and the mass of each parallelogram's
        beams μₑ [kg] (none for massless beams).
    meanings
        Symbol → (what it is, SI unit) for the symbols the builder created.
    notes
        What the builder decided and why.
    latex_names
        LaTeX for symbols whose element name is not an identifier (``k_{a.ps}``).
    geometric_stiffness
        False when the load term was left out on purpose (``axial_forces="none"``
        or a file with ``geometric_stiffness: false``); the model then stands for
        ``mech.linearize(geometric_stiffness=False)`` and λ is not checked.
    """

    M: sp.Matrix
    K: sp.Matrix
    C: sp.Matrix
    inputs: dict[str, sp.Matrix]
    outputs: dict[str, sp.Matrix]
    coordinates: list[str]
    independent: list[str]
    masses: dict[str, sp.Expr]
    stiffnesses: dict[str, sp.Expr]
    lengths: dict[str, sp.Expr]
    couplings: dict[str, sp.Expr]
    axial_forces: dict[str, sp.Expr]
    deflections: dict[str, sp.Expr] = field(default_factory=dict)
    beam_masses: dict[str, sp.Expr] = field(default_factory=dict)
    meanings: dict[sp.Symbol, tuple[str, str]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    name: str = "mechanism"
    latex_names: dict[sp.Symbol, str] = field(default_factory=dict)
    geometric_stiffness: bool = True
    _function: Any = field(default=None, repr=False, compare=False)

    @property
    def symbols(self) -> list[sp.Symbol]:
        """Every free symbol of M, K, Q and c, sorted by name."""
        found: set[sp.Symbol] = set()
        for matrix in [self.M, self.K, *self.inputs.values(), *self.outputs.values()]:
            found |= matrix.free_symbols
        return sorted(found, key=lambda s: s.name)

    def values(self, mech, given: Mapping[sp.Symbol | str, float] | None = None) -> dict[sp.Symbol, float]:
        """Numbers [SI] for the symbols, read from ``mech`` and its operating point.

        A symbol that stands (up to a constant factor) for one mass,
        stiffness, length, deflection, constraint force or coupling takes
        that quantity's value; ``given`` supplies the rest.  Every expression
        is then checked against the quantity it represents.

        Raises
        ------
        ModelError
            If ``mech`` has other coordinates or elements, if a symbol has no
            value, or if the closed form does not hold for ``mech`` (e.g. a
            constraint force it dropped is not zero there).
        """
        self._check_structure(mech)
        pairs = self._quantities(mech)
        assigned = _read_off(pairs, {_symbol(k): float(v) for k, v in (given or {}).items()})
        problems = _mismatches(pairs, assigned)
        if problems:
            more = f" (and {len(problems) - 2} more)" if len(problems) > 2 else ""
            raise ModelError(
                "the closed form does not describe this mechanism: "
                + "; ".join(problems[:2])
                + more
                + "; rebuild it with couplings='per-flexure' and axial_forces='symbols' for the general form",
                file=mech.data.file,
            )
        return {s: assigned[s] for s in self.symbols if s in assigned}

    def evaluate(self, mech, given: Mapping[sp.Symbol | str, float] | None = None) -> LinearModel:
        """The numeric :class:`~flexnet.model.linear.LinearModel` of ``mech`` from the closed form.

        Equal to ``mech.linearize(geometric_stiffness=self.geometric_stiffness)``
        up to roundoff when the closed form describes ``mech`` (see :meth:`values`).
        """
        numbers = self.values(mech, given)
        symbols = self.symbols
        M, K, C, *channels = (
            np.asarray(v, dtype=float) for v in self._compiled()(*[numbers[s] for s in symbols])
        )
        inputs = dict(zip(self.inputs, (q.ravel() for q in channels[: len(self.inputs)])))
        outputs = dict(zip(self.outputs, (c.ravel() for c in channels[len(self.inputs) :])))
        return LinearModel(
            M=M,
            K=K,
            C=C,
            coordinates=list(self.coordinates),
            independent=list(self.independent),
            inputs=inputs,
            outputs=outputs,
            damping=dict(mech.data.damping),
            operating_point=mech.operating_point(),
            name=self.name,
            units=mech.units,
        )

    def _compiled(self):
        """M, K, C, Q…, c… as one numpy function of :attr:`symbols` (built once)."""
        if self._function is None:
            matrices = [self.M, self.K, self.C, *self.inputs.values(), *self.outputs.values()]
            self._function = sp.lambdify(self.symbols, matrices, modules="numpy", cse=True)
        return self._function

    def _check_structure(self, mech) -> None:
        if list(mech.coordinates) != self.coordinates or list(mech.independent) != self.independent:
            raise ModelError(
                "the closed form was built over independent coordinates "
                f"{', '.join(self.independent)}; this mechanism has {', '.join(mech.independent)}",
                file=mech.data.file,
            )
        names = {e.name for e in mech.elements}
        missing = sorted(set(self.stiffnesses) - names)
        if missing or set(mech.stages) != set(self.masses):
            raise ModelError("the closed form was built for other stages or elements", file=mech.data.file)

    def _quantities(self, mech) -> list[tuple[str, sp.Expr, float, float]]:
        """(label, expression, value [SI], tolerance) for every represented quantity."""
        op = mech.operating_point()
        elements = {e.name: e for e in mech.elements}
        flexures = [e for e in mech.elements if e.constraint_count]
        force_scale = max((e.stiffness * e.length for e in flexures), default=1.0)
        out = []
        for stage, expr in self.masses.items():
            mass = mech.stages[stage].mass
            out.append((f"mass of stage {stage}", expr, mass, PARAMETER_TOLERANCE * mass))
        for name, expr in self.stiffnesses.items():
            k = elements[name].stiffness
            out.append((f"stiffness of {name}", expr, k, PARAMETER_TOLERANCE * k))
        for name, expr in self.beam_masses.items():
            value = elements[name].beam_mass
            out.append((f"beam mass of {name}", expr, value, PARAMETER_TOLERANCE * max(value, 1e-30)))
        for name, expr in self.lengths.items():
            length = elements[name].length
            out.append((f"length of {name}", expr, length, PARAMETER_TOLERANCE * length))
        for name, expr in self.deflections.items():
            length = elements[name].length
            out.append(
                (f"deflection of {name}", expr, op.deflections[name], OPERATING_POINT_TOLERANCE * length)
            )
        checked_forces = self.axial_forces if self.geometric_stiffness else {}
        for name, expr in checked_forces.items():
            tolerance = OPERATING_POINT_TOLERANCE * force_scale
            out.append((f"constraint force of {name}", expr, op.axial_forces[name], tolerance))
        for name, expr in self.couplings.items():
            a = float(_SLOPE) * op.deflections[name] / elements[name].length
            out.append((f"coupling of {name}", expr, a, OPERATING_POINT_TOLERANCE))
        return out

    # --- presentation ----------------------------------------------------
    def matrices(self) -> dict[str, sp.Matrix]:
        """``M``, ``K``, ``Q_<input>``, ``c_<output>`` in print order."""
        out = {"M": self.M, "K": self.K}
        out.update({f"Q_{n}": q for n, q in self.inputs.items()})
        out.update({f"c_{n}": c for n, c in self.outputs.items()})
        return out

    def latex(self) -> str:
        """The matrices as LaTeX display equations, one per line."""
        z = r",\ ".join(_latex_coordinate(c) for c in self.independent)
        lines = [rf"% {self.name}: z = ({z})"]
        for key, matrix in self.matrices().items():
            label = key if "_" not in key else "{}_{{\\mathrm{{{}}}}}".format(*key.split("_", 1))
            lines.append(rf"{label} = {sp.latex(matrix, symbol_names=self.latex_names)}")
        return "\n".join(lines)

    def pretty(self) -> str:
        """The matrices as unicode text."""
        blocks = [f"{self.name}: z = ({', '.join(self.independent)})"]
        for key, matrix in self.matrices().items():
            blocks.append(f"{key} =\n{sp.pretty(matrix, use_unicode=True, wrap_line=False)}")
        return "\n\n".join(blocks)


def _read_off(pairs, assigned: dict[sp.Symbol, float]) -> dict[sp.Symbol, float]:
    """Give each symbol that stands, up to a constant factor, for one quantity its value."""
    assigned = dict(assigned)
    for _, expr, value, _ in pairs:
        factor, symbol = sp.sympify(expr).as_coeff_Mul()
        if isinstance(symbol, sp.Symbol) and factor != 0 and symbol not in assigned:
            assigned[symbol] = value / float(factor)
    return assigned


def _mismatches(pairs, assigned: Mapping[sp.Symbol, float]) -> list[str]:
    """Quantities the closed form, with ``assigned`` values, does not reproduce."""
    numbers = {s: sp.Float(v, 17) for s, v in assigned.items()}
    problems = []
    for label, expr, value, tolerance in pairs:
        expr = sp.sympify(expr)
        got = expr.xreplace(numbers)
        if got.free_symbols:
            missing = ", ".join(sorted(s.name for s in got.free_symbols))
            problems.append(f"{label}: no value for {missing} (pass it in `given`)")
        elif abs(float(got) - value) > tolerance:
            form = f"{sp.sstr(expr)} = " if expr.free_symbols else ""
            problems.append(f"{label} is {value:.6g} here, but the closed form takes {form}{float(got):.6g}")
    return problems


def _latex_coordinate(name: str) -> str:
    stage, _, axis = name.rpartition(".")
    return rf"{axis}_{{\mathrm{{{stage}}}}}"


def _symbol(value: sp.Symbol | str) -> sp.Symbol:
    return value if isinstance(value, sp.Symbol) else sp.Symbol(value)


def _as_expression(value: Any) -> sp.Expr:
    """A user's name (→ a symbol), a number or a sympy expression."""
    if isinstance(value, str):
        if not value.isidentifier():
            raise ModelError(f"`{value}` is not a symbol name; pass a sympy expression for anything else")
        return sp.Symbol(value)
    return sp.sympify(value)


_NON_WORD = re.compile(r"\W")


class _Namer:
    """Default symbols: ``m1`` for stage ``1``, ``k_a_ps`` for element ``a.ps``.

    Symbols carry no assumptions, so ``sympy.Symbol("m1")`` and
    ``sympify("m1")`` are the same symbol; names are identifiers so printed
    expressions parse back; where an element name is not an identifier its
    LaTeX form keeps it (``k_{\\mathrm{a.ps}}``).
    """

    def __init__(self) -> None:
        self.latex: dict[sp.Symbol, str] = {}

    def __call__(self, prefix: str, name: str = "") -> sp.Symbol:
        if not name:
            return sp.Symbol(prefix)
        if prefix == "k" and re.fullmatch(r"k[A-Za-z0-9]*", name):
            return sp.Symbol(name)  # a spring named k4 keeps its name
        if name.isdigit():
            return sp.Symbol(f"{prefix}{name}")
        symbol = sp.Symbol(f"{prefix}_{_NON_WORD.sub('_', name)}")
        if _NON_WORD.search(name):
            head = r"\lambda" if prefix == "lambda" else prefix
            self.latex[symbol] = rf"{head}_{{\mathrm{{{name}}}}}"
        return symbol


def _exact(value: float) -> sp.Expr:
    """A direction cosine as an exact number where it is one (±1, 0, √2/2, …)."""
    guess = sp.nsimplify(float(value), [sp.sqrt(2), sp.sqrt(3)])
    return guess if abs(float(guess) - value) <= 1e-15 else sp.Float(value)


def _unit_vector(vector: np.ndarray) -> sp.Matrix:
    return sp.Matrix([_exact(v) for v in vector])


def _rotated(d: sp.Matrix) -> sp.Matrix:
    """n = d rotated by +90°."""
    return sp.Matrix([-d[1], d[0]])


def _incidence(element: Element, index: Mapping[str, int]) -> sp.Matrix:
    """B (2 × coordinates) with r = u_b - u_a = B q (ground and bearings contribute 0)."""
    B = sp.zeros(2, len(index))
    for stage, sign in ((element.b, 1), (element.a, -1)):
        for k, axis in enumerate(AXES):
            i = index.get(coordinate_name(stage, axis))
            if i is not None:
                B[k, i] += sign
    return B


def _channel_vector(channel, index: Mapping[str, int]) -> sp.Matrix:
    """Generalized force of a unit force along the channel (and its output row, transposed)."""
    f = sp.zeros(len(index), 1)
    direction = _unit_vector(channel.direction)
    for k, axis in enumerate(AXES):
        i = index.get(coordinate_name(channel.stage, axis))
        if i is not None:
            f[i] += direction[k]
    return f


# --- choosing the symbols ------------------------------------------------------
def _user_or_default(given, names, default) -> dict[str, sp.Expr]:
    given = dict(given or {})
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ModelError(f"no stage or element named {', '.join(unknown)} (known: {', '.join(names)})")
    return {n: _as_expression(given[n]) if n in given else default(n) for n in names}


def _lengths(flexures, given, namer) -> dict[str, sp.Expr]:
    """One symbol ``L`` when every parallelogram has the same length, else ``L_<name>``."""
    shared = len({e.length for e in flexures}) == 1
    return _user_or_default(
        given, [e.name for e in flexures], lambda n: namer("L") if shared else namer("L", n)
    )


def _couplings(mech, flexures, lengths, mode, namer, notes):
    """aₑ for each flexure (and tₑ in ``"deflections"`` mode)."""
    names = [e.name for e in flexures]
    if isinstance(mode, Mapping):
        return _user_or_default(mode, names, lambda n: namer("a", n)), {}
    if mode not in COUPLING_MODES:
        raise ModelError(f"couplings must be one of {', '.join(COUPLING_MODES)} or a mapping, got {mode!r}")
    if mode == "deflections":
        t = {n: namer("t", n) for n in names}
        return {n: _SLOPE * t[n] / lengths[n] for n in names}, t
    if mode in ("auto", "shared") and flexures:
        t = mech.operating_point().deflections
        ratios = [abs(t[e.name]) / e.length for e in flexures]
        if max(ratios) > 0 and max(ratios) - min(ratios) <= OPERATING_POINT_TOLERANCE * max(ratios):
            a = namer("a")
            notes.append(
                f"every parallelogram deflects |t|/L = {ratios[0]:.6g} at the operating point: "
                "one coupling a = (6/5)|t|/L, with the sign of each flexure's deflection"
            )
            return {e.name: (a if t[e.name] > 0 else -a) for e in flexures}, {}
        if mode == "shared":
            raise ModelError(
                "the parallelograms do not all deflect by the same nonzero |t|/L at this operating point; "
                "use couplings='per-flexure'",
                file=mech.data.file,
            )
        notes.append(
            "the parallelograms deflect differently (or not at all): one coupling aₑ = (6/5)tₑ/Lₑ per flexure"
        )
    return {n: namer("a", n) for n in names}, {}


def _axial_forces(mech, flexures, mode, namer, notes) -> dict[str, sp.Expr]:
    """λₑ for each flexure (0 where dropped)."""
    names = [e.name for e in flexures]
    if isinstance(mode, Mapping):
        return _user_or_default(mode, names, lambda n: namer("lambda", n))
    if mode not in AXIAL_FORCE_MODES:
        raise ModelError(
            f"axial_forces must be one of {', '.join(AXIAL_FORCE_MODES)} or a mapping, got {mode!r}"
        )
    if mode == "none" or (mode == "auto" and not mech.data.geometric_stiffness):
        notes.append("no load-stiffening term Σλₑ∇²gₑ (the paper's linearize-at-the-onset model)")
        return {n: sp.Integer(0) for n in names}
    if mode == "symbols" or not flexures:
        return {n: namer("lambda", n) for n in names}
    forces = mech.operating_point().axial_forces
    scale = max(e.stiffness * e.length for e in flexures)
    kept = {n for n in names if abs(forces[n]) > OPERATING_POINT_TOLERANCE * scale}
    dropped = [n for n in names if n not in kept]
    if dropped:
        notes.append(
            f"axial force λ = 0 at the operating point in {', '.join(dropped)}: no load term for "
            + ("them" if len(dropped) > 1 else "it")
        )
    return {n: namer("lambda", n) if n in kept else sp.Integer(0) for n in names}


# --- the closed form -----------------------------------------------------------
def _velocity_map(G: sp.Matrix, dependent: list[int], independent: list[int]) -> sp.Matrix:
    """C with q̇ = C ż, from G ż-split as in :func:`flexnet.model.elimination.velocity_map`.

    Layout (rows permuted back to coordinate order by P)::

              ┌ I             ┐  independent coordinates
        C = P │               │
              └ -G_D⁻¹ G_I    ┘  dependent coordinates
    """
    C = sp.zeros(G.cols, len(independent))
    for column, i in enumerate(independent):
        C[i, column] = 1
    if dependent:
        G_D = G.extract(list(range(G.rows)), dependent)
        G_I = G.extract(list(range(G.rows)), independent)
        solved = G_D.LUsolve(-G_I).applyfunc(sp.cancel)
        for row, j in enumerate(dependent):
            C[j, :] = solved[row, :]
    return C


def _tidy(expr: sp.Expr, around: list[sp.Symbol]) -> sp.Expr:
    """A readable form: powers of the operating-point symbols ``around`` with
    factored coefficients, over a common denominator only where one is needed
    (a monomial denominator such as 5L is spread over the terms)."""
    numerator, denominator = sp.fraction(sp.cancel(expr))
    if denominator.is_Add:
        numerator, denominator = sp.expand(numerator), _signed_factor(denominator)
    else:
        numerator, denominator = sp.expand(numerator / denominator), sp.Integer(1)
    if not around:
        return _signed_factor(numerator) / denominator
    terms = sp.collect(numerator, around, evaluate=False)
    return sp.Add(*(monomial * _signed_factor(c) for monomial, c in terms.items())) / denominator


def _signed_factor(expr: sp.Expr) -> sp.Expr:
    """factor(), with a leading minus sign kept outside: -(m2 + 2 m4), not -m2 - 2 m4.

    Sums of more than :data:`_FACTOR_TERMS` terms are left expanded: factoring
    them costs minutes for the XY stage and does not make them readable.
    """
    if len(sp.Add.make_args(expr)) > _FACTOR_TERMS:
        return expr
    if expr.could_extract_minus_sign():
        return sp.Mul(-1, sp.factor(-expr), evaluate=False)
    return sp.factor(expr)


_FACTOR_TERMS = 12


def _stages_rotate(names: list[str]) -> str:
    """'stage `a` rotates' or 'stages `a`, `b` rotate'."""
    listed = ", ".join(f"`{n}`" for n in names)
    return f"stage {listed} rotates" if len(names) == 1 else f"stages {listed} rotate"


def _check_symbolic(mech) -> None:
    """The closed form covers the paper's model: stages that translate, elements with a symbolic form."""
    rotating = [name for name, stage in mech.stages.items() if stage.rotates]
    if rotating:
        raise ModelError(
            f"the closed form covers stages that translate (the paper's model); "
            f"{_stages_rotate(rotating)} (an `inertia`): use the numeric model (flexnet modes, zeros, matrices)",
            file=mech.data.file,
        )
    for e in mech.elements:
        if "symbolic" not in e.capabilities:
            covered = [t.tag for t in registry.types() if "symbolic" in t.supports]
            raise ModelError(
                f"element {mech.data.where(e.name)} ({e.kind}) has no closed form: the closed form covers "
                f"the element types {', '.join(covered)} (springs along a direction, not torsional ones)",
                file=mech.data.file,
            )


def _beam_masses(mech, flexures, mode, namer) -> dict[str, sp.Expr]:
    """μₑ for the flexures whose beams carry mass [kg] (see :func:`symbolic_model`)."""
    names = [e.name for e in flexures if e.mass_field]
    if isinstance(mode, Mapping):
        return _user_or_default(mode, names, lambda n: namer("mb", n))
    if mode not in BEAM_MASS_MODES:
        raise ModelError(
            f"beam_masses must be one of {', '.join(BEAM_MASS_MODES)} or a mapping, got {mode!r}"
        )
    if mode == "none":
        return {}
    masses = {e.name: e.mass_value for e in flexures}
    return {n: namer("mb", n) for n in names if mode == "symbols" or masses[n] > 0}


def _incidence_ends(element, index: Mapping[str, int]) -> sp.Matrix:
    """(u_a; u_b) = B q, 4 × coordinates (ground and bearings contribute 0)."""
    B = sp.zeros(4, len(index))
    for end, stage in enumerate((element.a, element.b)):
        for k, axis in enumerate(("x", "y")):
            i = index.get(coordinate_name(stage, axis))
            if i is not None:
                B[2 * end + k, i] = 1
    return B


def symbolic_model(
    mech,
    *,
    masses: Mapping[str, Any] | None = None,
    stiffnesses: Mapping[str, Any] | None = None,
    lengths: Mapping[str, Any] | None = None,
    couplings: str | Mapping[str, Any] = "auto",
    axial_forces: str | Mapping[str, Any] = "auto",
    beam_masses: str | Mapping[str, Any] = "auto",
) -> SymbolicModel:
    """The closed-form linear model of ``mech`` (the paper's eq. (5) for SR4DOF).

    Parameters
    ----------
    mech
        A :class:`flexnet.Mechanism`; its elements, graph and choice of
        independent coordinates (``mech.elimination``) are used as they are.
    masses
        Stage name → symbol name or sympy expression [kg]; default ``m1`` for
        stage ``1``, ``m_ms`` for stage ``ms``.
    stiffnesses
        Element name → symbol or expression [N/m]; default ``k12`` for
        flexure ``12``, ``k_a_ps`` for ``a.ps``; a spring named ``k4`` keeps ``k4``.
    lengths
        Parallelogram name → symbol or expression [m]; default ``L`` when all
        lengths are equal, else ``L_<name>``.  Lengths appear only in the
        load term λₑ (6/5)/Lₑ and with ``couplings="deflections"``.
    couplings
        ``"auto"`` (one ``a`` if every flexure deflects the same |t|/L, else
        ``"per-flexure"``), ``"shared"`` (one ``a``, or an error),
        ``"per-flexure"`` (``a12``, ``a_c_ps``, … = (6/5)tₑ/Lₑ [-]),
        ``"deflections"`` (aₑ = (6/5)tₑ/Lₑ with symbols tₑ [m]), or a mapping
        flexure → expression (unlisted flexures get their own symbol).
    axial_forces
        ``"auto"`` (a symbol λₑ [N] only where the operating point's constraint
        force is not zero; none if the file turns geometric stiffness off),
        ``"symbols"`` (every flexure), ``"none"`` (no load term), or a mapping.
    beam_masses
        ``"auto"`` (a symbol μₑ [kg], default ``mb12``, for each parallelogram
        whose ``beam_mass`` is not zero), ``"symbols"`` (every parallelogram),
        ``"none"`` (massless beams, the paper's model), or a mapping.  Each
        adds μₑ Bₑᵀ M_b(aₑ) Bₑ to M, the consistent mass of the guided-beam
        velocity field (flexnet.model.elements.parallelogram; docs/theory.md).

    Returns
    -------
    SymbolicModel
        M [kg], K [N/m], Q per input, c per output over ``mech.independent``.

    Raises
    ------
    ModelError
        For unknown names or modes, an element type without symbolic
        physics, or ``couplings="shared"`` where the flexures differ.
    """
    notes: list[str] = []
    namer = _Namer()
    _check_symbolic(mech)
    flexures = [e for e in mech.elements if e.constraint_count]
    mass = _user_or_default(masses, list(mech.stages), lambda s: namer("m", s))
    stiffness = _user_or_default(stiffnesses, [e.name for e in mech.elements], lambda n: namer("k", n))
    length = _lengths(flexures, lengths, namer)
    coupling, deflection = _couplings(mech, flexures, length, couplings, namer, notes)
    axial = _axial_forces(mech, flexures, axial_forces, namer, notes)
    beam_mass = _beam_masses(mech, flexures, beam_masses, namer)

    index = {c: i for i, c in enumerate(mech.coordinates)}
    incidence = {e.name: _incidence(e, index) for e in mech.elements}
    G = _constraint_jacobian(flexures, coupling, incidence, len(index))
    C = _velocity_map(G, [index[c] for c in mech.elimination.dependent], [index[c] for c in mech.independent])
    masses_q = sp.diag(*[mass[c.rpartition(".")[0]] for c in mech.coordinates])
    for e in flexures:
        if e.name in beam_mass:  # the beams' own mass on the guided-beam velocity field
            ends = _incidence_ends(e, index)
            masses_q += beam_mass[e.name] * ends.T * e.symbolic_mass(_exact, coupling[e.name]) * ends
    stiffness_q = sp.zeros(len(index), len(index))
    for e in mech.elements:
        h = e.symbolic_stiffness(_exact, stiffness[e.name], length.get(e.name), axial.get(e.name, 0))
        stiffness_q += incidence[e.name].T * h * incidence[e.name]

    operating_point = set().union(
        *(sp.sympify(v).free_symbols for v in [*coupling.values(), *axial.values()])
    )
    around = sorted(operating_point - set(length.values()), key=str)

    def tidy(matrix: sp.Matrix) -> sp.Matrix:
        return matrix.applyfunc(lambda x: _tidy(x, around))

    model = SymbolicModel(
        M=tidy(C.T * masses_q * C),
        K=tidy(C.T * stiffness_q * C),
        C=C,
        inputs={n: tidy(C.T * _channel_vector(ch, index)) for n, ch in mech.data.inputs.items()},
        outputs={n: tidy(_channel_vector(ch, index).T * C) for n, ch in mech.data.outputs.items()},
        coordinates=list(mech.coordinates),
        independent=list(mech.independent),
        masses=mass,
        stiffnesses=stiffness,
        lengths=length,
        couplings=coupling,
        axial_forces=axial,
        deflections=deflection,
        beam_masses=beam_mass,
        notes=notes,
        name=mech.name,
        latex_names=namer.latex,
        geometric_stiffness=axial_forces != "none"
        and (axial_forces != "auto" or mech.data.geometric_stiffness),
    )
    used = set(model.symbols)
    model.lengths = {n: v for n, v in length.items() if sp.sympify(v).free_symbols & used}
    model.meanings = _meanings(mech, model)
    return model


def _constraint_jacobian(flexures, coupling, incidence, n: int) -> sp.Matrix:
    """G = ∂g/∂q at the operating point: one row (d + aₑ n)ᵀ Bₑ per parallelogram (eq. 4)."""
    rows = []
    for e in flexures:
        rows.append(e.symbolic_constraint(_exact, coupling[e.name]) * incidence[e.name])
    return sp.Matrix.vstack(*rows) if rows else sp.zeros(0, n)


def _meanings(mech, model: SymbolicModel) -> dict[sp.Symbol, tuple[str, str]]:
    """Symbol → (description, SI unit) for every symbol that stands for one named quantity."""
    out: dict[sp.Symbol, tuple[str, str]] = {}

    def describe(expr, text, unit):
        _, symbol = sp.sympify(expr).as_coeff_Mul()
        if isinstance(symbol, sp.Symbol) and symbol not in out:
            out[symbol] = (text, unit)

    def shared(values, expr):
        _, symbol = sp.sympify(expr).as_coeff_Mul()
        return sum(sp.sympify(v).as_coeff_Mul()[1] == symbol for v in values) > 1

    for stage, expr in model.masses.items():
        describe(expr, f"mass of stage {stage}", "kg")
    for e in mech.elements:
        what = "transverse stiffness" if e.constraint_count else "stiffness"
        describe(model.stiffnesses[e.name], f"{what} of {e.kind} {e.name}", "N/m")
    for name, expr in model.beam_masses.items():
        describe(expr, f"mass of the beams of parallelogram {name}", "kg")
    for name, expr in model.couplings.items():
        if shared(model.couplings.values(), expr):
            describe(expr, "coupling (6/5)|t|/L of every parallelogram (sign of its deflection)", "-")
        describe(expr, f"coupling (6/5)t/L of parallelogram {name}", "-")
    for name, expr in model.deflections.items():
        describe(expr, f"transverse deflection t of parallelogram {name}", "m")
    for name, expr in model.axial_forces.items():
        describe(expr, f"axial force λ (tension +) of parallelogram {name}", "N")
    for name, expr in model.lengths.items():
        describe(
            expr, "beam length" if shared(model.lengths.values(), expr) else f"beam length of {name}", "m"
        )
    return {s: out[s] for s in model.symbols if s in out}
