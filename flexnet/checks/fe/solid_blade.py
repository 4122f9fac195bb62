"""Solid finite elements of one thin blade (OpenSeesPy): its effective bending modulus.

A blade of length L, height H and thickness T bends across its thickness.
Beam theory gives a clamped-guided blade (one end clamped, the other a rigid
face that translates across the blade without turning) the stiffness
F/δ = 12 E' I/L³, I = H T³/12, with a bending modulus E' that lies between
Young's modulus E (a section free to curl anticlastically) and the plate
modulus E/(1 − ν²) (a section held flat).  This module measures it from
linear solid finite elements:

* :func:`guided_blade_modulus`: the clamped-guided blade,
  E_eff = F L³/(12 I δ), F the tip force that moves the tip face by δ;
* :func:`pure_bending_modulus`: a strip without clamps in pure bending,
  E_eff = M/(κ I), free to curl (exactly E) or held from it (exactly
  E/(1 − ν²)): the two limits, and a check of the element.

docs/theory.md, "The bending modulus of wide blades", has the results, and
``python benchmarks/wide_blade_modulus.py`` computes them.

The model
---------
* Axes: x along the blade (0 ≤ x ≤ L), y across it through the thickness
  (−T/2 ≤ y ≤ T/2), z up the height.  Only the half 0 ≤ z ≤ H/2 is meshed:
  z = 0 is a plane of symmetry (u_z = 0 on it), and forces and moments are
  doubled.
* A structured grid of hexahedra (:class:`Mesh`): ``through`` elements
  across T, ``along`` elements along L graded geometrically toward both
  ends, and elements of about ``across_size`` up H/2 graded toward the free
  edge z = H/2.  The default element is ``20NodeBrick`` (quadratic
  serendipity, 3 × 3 × 3 Gauss points): its complete quadratic field holds
  the pure-bending solution exactly, anticlastic curl included, so it does
  not shear-lock in bending and needs only two elements through T.
  ``SSPbrick`` (8 nodes, enhanced assumed strain) is an independent
  element; ``stdBrick`` (plain trilinear) shear-locks in bending (+15 % on a
  fine mesh) and is offered only to show it.
* One linear elastic isotropic material (E, ν), one linear static
  analysis (``Transformation`` constraints, ``UmfPack``).

OpenSees holds one global model: these functions are not thread-safe; each
builds its own model and wipes it before returning (run cases in parallel
in separate processes).

Examples
--------
>>> from flexnet.checks.fe.solid_blade import guided_blade_modulus
>>> r = guided_blade_modulus(50e-3, 0.5e-3, 0.5e-3, modulus=210e9, nu=0.3)  # doctest: +SKIP
>>> round(r.ratio, 4), round(r.plate_ratio, 4)  # doctest: +SKIP
(1.0016, 0.9115)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from flexnet.checks.fe.model import opensees
from flexnet.errors import ConvergenceError

__all__ = [
    "Mesh",
    "BladeModulus",
    "MESH",
    "PURE_BENDING_MESH",
    "DELTA_OVER_L",
    "BENDING_ANGLE",
    "guided_blade_modulus",
    "pure_bending_modulus",
]

#: The elements a :class:`Mesh` may use: the 20-node serendipity brick and two 8-node bricks.
ELEMENTS = ("20NodeBrick", "SSPbrick", "stdBrick")
#: The tip displacement δ of the guided blade over its length [-] (linear: any small value gives the same E_eff).
DELTA_OVER_L = 1e-3
#: The end rotation θ of the strip in pure bending [rad] (linear: any small value gives the same E_eff).
BENDING_ANGLE = 1e-3


@dataclass(frozen=True)
class Mesh:
    """A structured hexahedral mesh of the half blade 0 ≤ z ≤ H/2.

    Attributes
    ----------
    element : str
        The OpenSees element: ``"20NodeBrick"``, ``"SSPbrick"`` or ``"stdBrick"``.
    through : int
        Elements through the thickness T (uniform).
    along : int
        Elements along the length L, graded geometrically toward both ends.
    along_ratio : float
        Largest over smallest element along L (the middle ones over the end ones) [-].
    across_size : float
        Target element size up the half height H/2 [m]; the count is
        ⌈(H/2)/across_size⌉ (:meth:`across`).
    across_ratio : float
        Largest over smallest element up H/2 (the smallest at the free edge) [-].
    """

    element: str = "20NodeBrick"
    through: int = 2
    along: int = 80
    along_ratio: float = 16.0
    across_size: float = 1.25e-3
    across_ratio: float = 2.0

    def __post_init__(self) -> None:
        if self.element not in ELEMENTS:
            raise ValueError(f"element must be one of {', '.join(ELEMENTS)}, got {self.element!r}")
        if min(self.through, self.along) < 1 or self.across_size <= 0:
            raise ValueError("through and along must be at least 1 and across_size positive")
        if min(self.along_ratio, self.across_ratio) < 1:
            raise ValueError("along_ratio and across_ratio must be at least 1")

    def across(self, height: float) -> int:
        """The number of elements up the half height H/2 of a blade ``height`` [m] high."""
        return max(1, math.ceil(height / 2 / self.across_size - 1e-9))

    def describe(self, height: float) -> str:
        """``"element through x along x across"`` for a blade ``height`` [m] high."""
        return f"{self.element} {self.through} x {self.along} x {self.across(height)}"


#: The default mesh: converged to better than 0.04 % (doubling the elements
#: through T, along L or up H moves E_eff by at most 0.032 %; docs/theory.md).
MESH = Mesh()
#: A mesh for :func:`pure_bending_modulus`: the field is uniform along the
#: strip, so ten even elements along it are plenty (the 20-node brick is exact).
PURE_BENDING_MESH = Mesh(along=10, along_ratio=1.0)


@dataclass(frozen=True)
class BladeModulus:
    """The effective bending modulus of a blade from solid finite elements.

    Attributes
    ----------
    modulus : float
        E_eff [Pa]: F L³/(12 I δ) for the guided blade, M/(κ I) in pure
        bending, with I = H T³/12.
    ratio : float
        E_eff/E [-].
    plate_ratio : float
        E_eff/(E/(1 − ν²)) [-].
    equilibrium : float
        The residual of equilibrium [-]: |F_tip + F_root|/|F_tip| for the
        guided blade, |ΣR_x|/Σ|R_x| over the turned end in pure bending
        (no net axial force).
    dofs : int
        Degrees of freedom of the model (3 per node, before constraints).
    seconds : float
        Wall time of the build and solve [s].
    """

    modulus: float
    ratio: float
    plate_ratio: float
    equilibrium: float
    dofs: int
    seconds: float


def _graded(n: int, length: float, ratio: float, both_ends: bool) -> np.ndarray:
    """n + 1 coordinates on [0, length] whose n intervals grow geometrically,
    largest/smallest = ``ratio``: from both ends toward the middle when
    ``both_ends``, else from ``length`` (the smallest) down to 0 (the largest)."""
    if ratio == 1.0 or n < 2:
        return np.linspace(0.0, length, n + 1)
    if both_ends:
        half = n // 2
        grow = ratio ** (np.arange(half) / max(half - 1, 1))
        sizes = np.concatenate([grow, [grow[-1]] * (n % 2), grow[::-1]])
    else:
        sizes = ratio ** (-np.arange(n) / (n - 1))
    x = np.concatenate([[0.0], np.cumsum(sizes)])
    return x / x[-1] * length


def _midpoints(x: np.ndarray) -> np.ndarray:
    """The coordinates ``x`` with the midpoint of every interval inserted (2n + 1 of them)."""
    out = np.empty(2 * len(x) - 1)
    out[0::2], out[1::2] = x, 0.5 * (x[1:] + x[:-1])
    return out


def _grid(length: float, height: float, thickness: float, mesh: Mesh) -> tuple[np.ndarray, ...]:
    """The node grid lines along x, y and z [m] (element edges' midpoints
    included for the 20-node brick)."""
    xs = _graded(mesh.along, length, mesh.along_ratio, both_ends=True)
    ys = np.linspace(-thickness / 2, thickness / 2, mesh.through + 1)
    zs = _graded(mesh.across(height), height / 2, mesh.across_ratio, both_ends=False)
    if mesh.element == "20NodeBrick":
        return _midpoints(xs), _midpoints(ys), _midpoints(zs)
    return xs, ys, zs


def _connectivity(quadratic: bool) -> tuple[tuple[int, int, int], ...]:
    """The grid offsets of an element's nodes in OpenSees's order: the 8
    corners, then for the 20-node brick the 4 mid-edges of the bottom face,
    the 4 of the top face and the 4 vertical mid-edges."""
    s = 2 if quadratic else 1
    corners = ((0, 0, 0), (s, 0, 0), (s, s, 0), (0, s, 0), (0, 0, s), (s, 0, s), (s, s, s), (0, s, s))
    if not quadratic:
        return corners
    edges = (
        (1, 0, 0), (2, 1, 0), (1, 2, 0), (0, 1, 0),
        (1, 0, 2), (2, 1, 2), (1, 2, 2), (0, 1, 2),
        (0, 0, 1), (2, 0, 1), (2, 2, 1), (0, 2, 1),
    )  # fmt: skip
    return corners + edges


def _blade(ops, length, height, thickness, modulus, nu, mesh: Mesh) -> tuple[dict, int]:
    """Build the half blade in a fresh OpenSees model; return {(i, j, k):
    node tag} on the grid (i along x, j along y, k along z) and the index of
    the last grid line along x (the end x = L)."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 3)
    ops.nDMaterial("ElasticIsotropic", 1, modulus, nu)
    xs, ys, zs = _grid(length, height, thickness, mesh)
    quadratic = mesh.element == "20NodeBrick"
    nodes: dict[tuple[int, int, int], int] = {}
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            for k, z in enumerate(zs):
                if quadratic and i % 2 + j % 2 + k % 2 > 1:  # serendipity: no face or body centres
                    continue
                nodes[(i, j, k)] = len(nodes) + 1
                ops.node(nodes[(i, j, k)], float(x), float(y), float(z))
    step, offsets, tag = (2 if quadratic else 1), _connectivity(quadratic), 0
    for i in range(0, len(xs) - 1, step):
        for j in range(0, len(ys) - 1, step):
            for k in range(0, len(zs) - 1, step):
                tag += 1
                ops.element(mesh.element, tag, *[nodes[(i + a, j + b, k + c)] for a, b, c in offsets], 1)
    return nodes, len(xs) - 1


def _solve(ops) -> None:
    """One linear static step of the loads, then the reactions."""
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("UmfPack")
    ops.test("NormDispIncr", 1e-12, 4)
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise ConvergenceError("the linear static analysis of the solid blade failed (OpenSees)")
    ops.reactions()


def _check(length: float, height: float, thickness: float, modulus: float, nu: float) -> None:
    """Refuse a blade that is not one: every size and E positive, -1 < ν < 1/2."""
    if min(length, height, thickness, modulus) <= 0 or not -1 < nu < 0.5:
        raise ValueError("length, height, thickness and modulus must be positive and -1 < nu < 0.5")


def _result(
    e_eff: float, modulus: float, nu: float, equilibrium: float, dofs: int, t0: float
) -> BladeModulus:
    """A :class:`BladeModulus` of E_eff [Pa] for Young's modulus E [Pa] and ν, timed from ``t0``."""
    return BladeModulus(
        modulus=e_eff,
        ratio=e_eff / modulus,
        plate_ratio=e_eff * (1 - nu**2) / modulus,
        equilibrium=equilibrium,
        dofs=dofs,
        seconds=time.perf_counter() - t0,
    )


def _clamp_and_guide(ops, nodes: dict, last: int, delta: float) -> tuple[list[int], list[int]]:
    """Clamp the face x = 0, guide the face x = L by δ across (u_y = δ,
    u_x = u_z = 0 at every node), hold u_z = 0 on the plane of symmetry;
    return the root and tip nodes."""
    root = [n for (i, _, _), n in nodes.items() if i == 0]
    tip = [n for (i, _, _), n in nodes.items() if i == last]
    for node in root:
        ops.fix(node, 1, 1, 1)
    for node in tip:
        ops.fix(node, 1, 0, 1)
    for (i, _, k), node in nodes.items():
        if k == 0 and 0 < i < last:
            ops.fix(node, 0, 0, 1)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    for node in tip:
        ops.sp(node, 2, delta)
    return root, tip


def _turn_end(ops, nodes: dict, last: int, restrain_curl: bool) -> list[int]:
    """Hold u_x = 0 on the plane x = 0 (and u_y at its node on y = 0, z = 0),
    u_z = 0 on z = 0 (everywhere with ``restrain_curl``); turn the end x = L/2
    as a plane, u_x = −θ y; return its nodes."""
    centre = max(j for _, j, _ in nodes) // 2  # the grid line y = 0 (y = -T/2 for one 8-node brick)
    for (i, j, k), node in nodes.items():
        fix = (int(i == 0), int(i == 0 and k == 0 and j == centre), int(k == 0 or restrain_curl))
        if any(fix):
            ops.fix(node, *fix)
    end = [n for (i, _, _), n in nodes.items() if i == last]
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    for node in end:
        ops.sp(node, 1, -BENDING_ANGLE * ops.nodeCoord(node, 2))
    return end


def guided_blade_modulus(
    length: float, height: float, thickness: float, *, modulus: float, nu: float, mesh: Mesh = MESH
) -> BladeModulus:
    """The effective bending modulus of a clamped-guided blade.

    The root face x = 0 is clamped (every node fixed).  Every node of the tip
    face x = L moves by the same δ = :data:`DELTA_OVER_L` · L across the blade
    (along y) and not at all along x or z: a rigid face that translates
    without turning, as the stage a flexure blade is clamped into.  From the
    tip force F (the sum of the tip reactions, both halves of the height),

        E_eff = F L³ / (12 I δ),   I = H T³ / 12.

    Parameters
    ----------
    length, height, thickness : float
        L, H and T [m].
    modulus, nu : float
        Young's modulus E [Pa] and Poisson's ratio ν [-].
    mesh : Mesh
        The mesh (default :data:`MESH`, converged to 0.04 %).

    Returns
    -------
    BladeModulus

    Raises
    ------
    FEUnavailableError
        If OpenSeesPy cannot be imported.
    ConvergenceError
        If OpenSees's analysis fails.
    """
    _check(length, height, thickness, modulus, nu)
    ops, t0, delta = opensees(), time.perf_counter(), DELTA_OVER_L * length
    try:
        nodes, last = _blade(ops, length, height, thickness, modulus, nu, mesh)
        root, tip = _clamp_and_guide(ops, nodes, last, delta)
        _solve(ops)
        force = 2 * sum(ops.nodeReaction(node, 2) for node in tip)  # both halves of the height
        root_force = 2 * sum(ops.nodeReaction(node, 2) for node in root)
    finally:
        ops.wipe()
    e_eff = force * length**3 / (12 * height * thickness**3 / 12 * delta)
    return _result(e_eff, modulus, nu, abs(force + root_force) / abs(force), 3 * len(nodes), t0)


def pure_bending_modulus(
    length: float,
    height: float,
    thickness: float,
    *,
    modulus: float,
    nu: float,
    restrain_curl: bool,
    mesh: Mesh = PURE_BENDING_MESH,
) -> BladeModulus:
    """The bending modulus of a strip without clamps in pure bending.

    The half strip 0 ≤ x ≤ L/2 is meshed (x = 0 its plane of symmetry:
    u_x = 0, one node fixed in y); its end x = L/2 turns as a plane by
    θ = :data:`BENDING_ANGLE`, u_x = −θ y, its other motions free: the exact
    Saint-Venant solution, so the section curls anticlastically
    (u_z ∝ ν y z) and E_eff = E.  With ``restrain_curl`` every node keeps
    u_z = 0 (cylindrical bending, a strip of an infinitely wide plate) and
    E_eff = E/(1 − ν²).  From the end moment M,

        E_eff = M / (κ I),   κ = θ / (L/2),   I = H T³ / 12.

    Parameters
    ----------
    length, height, thickness : float
        L (the whole strip), H and T [m].
    modulus, nu : float
        Young's modulus E [Pa] and Poisson's ratio ν [-].
    restrain_curl : bool
        Hold every node's u_z (no anticlastic curl).
    mesh : Mesh
        The mesh of the half strip (default :data:`PURE_BENDING_MESH`).

    Returns
    -------
    BladeModulus

    Raises
    ------
    FEUnavailableError, ConvergenceError
        As :func:`guided_blade_modulus`.
    """
    _check(length, height, thickness, modulus, nu)
    ops, t0, half = opensees(), time.perf_counter(), length / 2
    try:
        nodes, last = _blade(ops, half, height, thickness, modulus, nu, mesh)
        end = _turn_end(ops, nodes, last, restrain_curl)
        _solve(ops)
        forces = [ops.nodeReaction(node, 1) for node in end]
        moment = -2 * sum(f * ops.nodeCoord(node, 2) for f, node in zip(forces, end))
    finally:
        ops.wipe()
    e_eff = moment / (BENDING_ANGLE / half * height * thickness**3 / 12)
    return _result(e_eff, modulus, nu, abs(sum(forces)) / sum(abs(f) for f in forces), 3 * len(nodes), t0)
