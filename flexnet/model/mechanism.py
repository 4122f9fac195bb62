"""The :class:`Mechanism`: a loaded file, ready to solve and linearize."""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy import sparse

from flexnet.errors import ModelError, Problem, SchemaError
from flexnet.format.library import resolve
from flexnet.format.schema import MechanismSpec, json_schema, validate, validate_ignoring_unknown_keys
from flexnet.format.source import line_of, parse_yaml, read_yaml
from flexnet.model.elements import spec_models
from flexnet.model.elimination import Elimination, select_independent, velocity_map, velocity_maps
from flexnet.model.graph import MechanismData, build, operating_values, operating_values_many
from flexnet.model.kinematics import SPARSE_FROM, Assembly
from flexnet.model.linear import LinearModel
from flexnet.model.quantities import Units

if TYPE_CHECKING:
    import networkx as nx

from flexnet.model.statics import (
    OperatingPoint,
    solve_operating_point,
    solve_operating_points,
)

__all__ = ["Mechanism", "load", "loads", "check", "validate_file", "file_schema", "OWN_MODE_MARGIN"]

#: The band a lumped model describes ends this factor below the lowest mode it
#: lacks (the rule of :func:`flexnet.checks.fe.compare.band_edge`; for SR4DOF of real
#: aluminium beams the beams' first clamped-clamped mode, 1525 Hz, is the FE's
#: first unmatched mode to 0.013 %, docs/validation-fe.md).
OWN_MODE_MARGIN = 2.0


class Mechanism:
    """A planar flexure mechanism: stages joined by flexures.

    Build one with :func:`load`.  Structure (coordinates, DOF, independent
    coordinates, graph) is available at once; the operating point and the
    linear model are computed on request and cached.

    Examples
    --------
    >>> import flexnet
    >>> mech = flexnet.load("mechanisms/sr4dof.yaml")
    >>> mech.dof, mech.independent
    (4, ['1.x', '1.y', '2.y', '3.y'])
    """

    def __init__(
        self,
        data: MechanismData,
        spec: MechanismSpec | None = None,
        overrides: dict[str, Any] | None = None,
        allow_free: bool = False,
    ):
        self.data = data
        self.spec = spec
        self.overrides = dict(overrides or {})
        self.allow_free = allow_free
        self.assembly = Assembly(data)
        self.elimination: Elimination = select_independent(self.assembly)

    # --- structure -------------------------------------------------------
    @property
    def name(self) -> str:
        return self.data.name

    @property
    def graph(self) -> nx.MultiGraph:
        """Stages (and ``ground``) as nodes, elements as edges (attribute ``element``)."""
        return self.data.graph

    @property
    def parameters(self) -> dict[str, float]:
        return self.data.parameters

    @property
    def stages(self):
        return self.data.stages

    @property
    def elements(self):
        return self.data.elements

    @property
    def coordinates(self) -> list[str]:
        return self.elimination.coordinates

    @property
    def independent(self) -> list[str]:
        return self.elimination.independent

    @property
    def n_constraints(self) -> int:
        return self.assembly.n_constraints

    @property
    def dof(self) -> int:
        return self.elimination.dof

    @property
    def notes(self) -> list[str]:
        return self.elimination.notes + self.data.warnings

    @cached_property
    def units(self) -> Units:
        """The units of the coordinates, channels, holding forces and parameters
        (:class:`flexnet.model.quantities.Units`)."""
        return Units.of(self.data, self.spec)

    # --- physics ---------------------------------------------------------
    @cached_property
    def _operating_point(self) -> OperatingPoint:
        return solve_operating_point(self.assembly)

    def operating_point(self) -> OperatingPoint:
        """The static equilibrium (see :mod:`flexnet.model.statics`)."""
        return self._operating_point

    def operating_point_at(self, initial: OperatingPoint | None = None, **parameters: Any) -> OperatingPoint:
        """The equilibrium for other values of parameters that only the
        ``operating_point`` section uses (prescribed displacements, loads),
        without rebuilding the mechanism; ``initial`` warm-starts Newton.

        The caller guarantees that ``parameters`` change nothing else
        (:func:`flexnet.studies.sweep.operating_only_parameters` tells which do).
        """
        targets, loads = operating_values(self.spec, {**self.overrides, **parameters}, self.data.file)
        return solve_operating_point(self.assembly, targets, loads, initial)

    def operating_points_at(
        self, initial: np.ndarray, parameters: list[dict[str, Any]]
    ) -> list[OperatingPoint]:
        """:meth:`operating_point_at` for many parameter sets at once (the same
        equilibria to the solver's tolerance), each from its row of ``initial``
        (points × unknowns z = [q, λ, F], :func:`~flexnet.model.statics.unknowns_of`):
        where the assembly stacks (:meth:`~flexnet.model.kinematics.Assembly.stacks`),
        full Newton steps for all points together
        (:func:`~flexnet.model.statics.solve_operating_points`); a point that
        does not converge there, and every point otherwise, one by one."""
        if not parameters:
            return []
        varying = {k: np.array([p[k] for p in parameters], float) for k in parameters[0]}
        targets, loads = operating_values_many(self.spec, self.overrides, varying, self.data.file)
        vectors = sum(
            (forces[:, None] * self.assembly.force_vector(ch) for ch, forces in loads),
            np.zeros((len(targets), self.assembly.n)),
        )
        out: list[OperatingPoint | None] = [None] * len(targets)
        if self.assembly.stacks():
            out = solve_operating_points(self.assembly, targets, vectors, np.asarray(initial, float))
        return [
            op if op is not None else solve_operating_point(self.assembly, t, f, guess)
            for op, t, f, guess in zip(out, targets, vectors, initial)
        ]

    def linearize_many(self, operating_points: list[OperatingPoint]) -> list[LinearModel]:
        """:meth:`linearize` about each of ``operating_points`` (the same models to
        roundoff), in one stacked evaluation where the assembly stacks and no
        element has mass of its own; one by one otherwise."""
        assembly = self.assembly
        if not (operating_points and assembly.stacks() and not assembly.has_element_mass()):
            return [self.linearize(operating_point=op) for op in operating_points]
        Q = np.array([op.q for op in operating_points])
        terms = assembly.stacked_static_terms(Q, np.array([op.multipliers for op in operating_points]))
        C = velocity_maps(assembly, self.elimination, terms.jacobian)
        stiffness = terms.elastic + terms.geometric if self.data.geometric_stiffness else terms.elastic
        Ct = C.swapaxes(1, 2)
        M = assembly.stage_mass_product(C, Q)
        K = Ct @ stiffness @ C
        K = 0.5 * (K + K.swapaxes(1, 2))
        forces = {n: assembly.force_vector(ch) for n, ch in self.data.inputs.items()}
        rows = {n: assembly.force_vector(ch) for n, ch in self.data.outputs.items()}
        return [
            self._linear_model(
                M[k],
                K[k],
                C[k],
                op,
                {n: f @ C[k] for n, f in forces.items()},
                {n: r @ C[k] for n, r in rows.items()},
            )
            for k, op in enumerate(operating_points)
        ]

    def linearize(
        self, geometric_stiffness: bool | None = None, operating_point: OperatingPoint | None = None
    ) -> LinearModel:
        """The linear model about the operating point (see :mod:`flexnet.model.linear`).

        Parameters
        ----------
        geometric_stiffness
            Include Σλ∇²g; default from the file (``geometric_stiffness``, true).
        operating_point
            Linearize about this equilibrium instead of the file's (see
            :meth:`operating_point_at`).
        """
        op = operating_point or self.operating_point()
        use_lambda = self.data.geometric_stiffness if geometric_stiffness is None else geometric_stiffness
        C = velocity_map(self.assembly, self.elimination, op.q)
        large = self.assembly.n > SPARSE_FROM
        stiffness = self.assembly.elastic_stiffness(op.q, keep_sparse=large)
        if use_lambda:
            stiffness = stiffness + self.assembly.constraint_hessian_sum(
                op.q, op.multipliers, keep_sparse=large
            )
        if large:  # C couples only through deflected flexures: its products are sparse
            sparse_C = sparse.csr_matrix(C)
            M = (sparse_C.T @ self.assembly.mass_matrix(op.q, keep_sparse=True) @ sparse_C).toarray()
            K = (sparse_C.T @ stiffness @ sparse_C).toarray()
        else:
            M = self.assembly.stage_mass_product(C, op.q)
            if self.assembly.has_element_mass():  # the beams' own inertia
                M = M + C.T @ self.assembly.element_mass_matrix(op.q) @ C
            K = C.T @ stiffness @ C
        M = 0.5 * (M + M.T) if self.assembly.has_element_mass() else M
        K = 0.5 * (K + K.T)
        forces = {n: self.assembly.force_vector(ch) for n, ch in self.data.inputs.items()}
        rows = {n: self.assembly.force_vector(ch) for n, ch in self.data.outputs.items()}
        if self.data.space.pose == 6:
            M, K, C, inputs, outputs = self._in_global_rotations(M, K, C, forces, rows, op.q)
            return self._linear_model(M, K, C, op, inputs, outputs)
        inputs = {n: C.T @ f for n, f in forces.items()}
        outputs = {n: r @ C for n, r in rows.items()}
        return self._linear_model(M, K, C, op, inputs, outputs)

    def _in_global_rotations(self, M, K, C, forces: dict, rows: dict, q: np.ndarray):
        """The linear model of a mechanism in space with its rotations taken as small
        rotations about the global axes at q: with δw = T_q δq
        (:meth:`~flexnet.model.kinematics.Assembly.rotation_rates`) and W = T_z⁻¹ on
        the independent coordinates, M, K → WᵀMW, WᵀKW (exact at equilibrium, where
        the second derivative of the change of coordinates meets a zero residual),
        C → CW, a moment m does the work m·δw (Q = Wᵀ Cᵀ T_qᵀ m) and a rotation output
        reads δw (c = dᵀ T_q C W)."""
        T = self.assembly.rotation_rates(q)
        position = {c: i for i, c in enumerate(self.coordinates)}
        idx = [position[c] for c in self.independent]
        W = np.linalg.inv(T[np.ix_(idx, idx)])
        CW = C @ W
        inputs = {n: CW.T @ (T.T @ f) for n, f in forces.items()}
        outputs = {n: (r @ T) @ CW for n, r in rows.items()}
        return W.T @ M @ W, W.T @ K @ W, CW, inputs, outputs

    def _linear_model(self, M, K, C, op: OperatingPoint, inputs: dict, outputs: dict) -> LinearModel:
        """The :class:`LinearModel` of matrices about ``op`` with this mechanism's names."""
        return LinearModel(
            M=M,
            K=K,
            C=C,
            coordinates=list(self.coordinates),
            independent=list(self.independent),
            inputs=inputs,
            outputs=outputs,
            damping=dict(self.data.damping),
            operating_point=op,
            name=self.name,
            band_hz=self.band_hz,
            units=self.units,
        )

    @property
    def band_hz(self) -> float | None:
        """Upper edge of the band the lumped model describes [Hz]: the lowest
        :attr:`~flexnet.model.elements.Element.own_mode_hz` over the elements divided
        by :data:`OWN_MODE_MARGIN`, or None when every element is massless."""
        own = [f for e in self.elements if (f := e.own_mode_hz)]
        return min(own) / OWN_MODE_MARGIN if own else None

    def with_parameters(self, **overrides: Any) -> Mechanism:
        """A new mechanism from the same file with parameters changed."""
        if self.spec is None:
            raise ValueError("this mechanism was not built from a file")
        return _from_spec(self.spec, {**self.overrides, **overrides}, {}, self.data.file, self.allow_free)

    def __repr__(self) -> str:
        return (
            f"<Mechanism {self.name!r}: {len(self.stages)} stages, {len(self.elements)} elements, "
            f"{len(self.coordinates)} coordinates, {self.dof} DOF>"
        )


def _from_spec(spec: MechanismSpec, overrides, lines, file, allow_free: bool = False) -> Mechanism:
    return Mechanism(build(spec, overrides, lines, file, allow_free), spec, overrides, allow_free)


def load(path: str | Path, allow_free: bool = False, **parameters: Any) -> Mechanism:
    """Load a mechanism file.

    Parameters
    ----------
    path
        YAML mechanism file.
    allow_free
        Accept stages with no path to ground (free-floating assemblies with
        0 Hz rigid-body modes); by default they are an error.
    **parameters
        Values replacing the file's parameter defaults (SI numbers or expressions).

    Raises
    ------
    flexnet.SchemaError
        For an invalid file (every problem listed, with field paths and lines).
    flexnet.ModelError
        For a valid file describing a mechanism that cannot be analysed.
    """
    data, lines = read_yaml(resolve(path))
    spec = validate_file(data, lines, str(path))
    return _from_spec(spec, parameters, lines, str(path), allow_free)


def check(path: str | Path, **parameters: Any) -> tuple[Mechanism | None, list[Problem]]:
    """Every problem of a mechanism file at once (``flexnet check``).

    Schema problems come first; when they are only unknown keys, the rest of
    the file is still evaluated so that its value problems (masses, names,
    expressions) are listed too.  A valid file whose mechanism cannot be
    analysed (no DOF, redundant constraints, an operating point beyond the
    model or out of reach) is a problem of the same list.  Returns the
    mechanism, its operating point solved, when there is no problem.
    """
    name = str(path)
    try:
        data, lines = read_yaml(resolve(path))
    except SchemaError as exc:
        return None, list(exc.problems)
    try:
        spec = validate_file(data, lines, name)
    except SchemaError as exc:
        problems = list(exc.problems)
        rest = validate_ignoring_unknown_keys(data, problems, spec_models(), lines, name)
        if rest is not None:
            try:
                build(rest, parameters, lines, name)
            except SchemaError as more:
                problems += more.problems
        return None, problems
    try:
        mech = _from_spec(spec, parameters, lines, name)
        mech.operating_point()
    except SchemaError as exc:
        return None, list(exc.problems)
    except ModelError as exc:
        problem = exc.problem()
        return None, [Problem(problem.path, problem.message, line_of(lines, problem.path))]
    return mech, []


def loads(text: str, name: str | None = None, allow_free: bool = False, **parameters: Any) -> Mechanism:
    """Load a mechanism from YAML text (see :func:`load`)."""
    data, lines = parse_yaml(text, file=name)
    spec = validate_file(data, lines, name)
    return _from_spec(spec, parameters, lines, name, allow_free)


def validate_file(data: dict, lines: dict[str, int] | None = None, file: str | None = None) -> MechanismSpec:
    """Validate a parsed file against the schema with every registered element type
    (:func:`flexnet.format.schema.validate`).

    Raises
    ------
    SchemaError
        Listing every problem with its field path and line.
    """
    return validate(data, spec_models(), lines, file)


def file_schema() -> dict:
    """The JSON Schema of mechanism files, with every registered element type
    (:func:`flexnet.format.schema.json_schema`; ``flexnet schema`` prints it)."""
    return json_schema(spec_models())
