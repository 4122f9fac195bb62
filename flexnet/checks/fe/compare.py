"""The lumped model against beam finite elements (:mod:`flexnet.checks.fe`) at one
operating point: frequencies, mode shapes, operating points and zeros, and
the 3/5 arc-length law of a single DPFM.

Pairing the modes
-----------------
The FE model has every mode of the lumped model and more: the axial modes
that the rigid arc-length constraints remove and, with beam mass, the beams'
own bending modes (from ~1.5 kHz for the Table 3 beams), which may fall
between the modes of a mechanism of real beams.  Each lumped mode is
therefore paired with one FE mode by its shape (:func:`match_modes`): over
the stage coordinates, weighted by the stage masses and inertias
W = diag(m, J), the modal assurance criterion

    MAC(l, φ) = (lᵀWφ)² / (lᵀWl · φᵀWφ)

(against the span of a repeated FE frequency: lᵀW S (SᵀW S)⁻¹ SᵀW l / lᵀW l),
and the one-to-one pairing of largest total MAC (the assignment problem,
:func:`scipy.optimize.linear_sum_assignment`).  Where the FE has no extra
mode among the low ones this is the pairing by rank.  FE modes left unpaired
have no counterpart in the lumped model.

The band the lumped model describes
-----------------------------------
Zeros are compared below the band edge

    f_edge = min(BAND_FACTOR × the lumped model's highest natural frequency,
                 the lowest FE mode without a lumped counterpart / BAND_FACTOR),

the second term keeping the band clear of the first beam-internal mode when
beams carry mass: near and above it a beam no longer follows the static
shapes the lumped beam mass is built on, and the FE has zeros of the beams'
own next to their poles.  Zeros beyond the edge are listed apart.

Units: frequencies and zeros s/2π in Hz, displacements in m, rotations in
rad, forces in N.

Examples
--------
>>> import flexnet
>>> from flexnet.checks.fe.compare import compare_frequencies
>>> result = compare_frequencies(flexnet.load("sr4dof", Y1o=0.05))  # doctest: +SKIP
>>> [f"{d:+.3%}" for d in result.relative_difference]  # doctest: +SKIP
['-0.000%', '+0.096%', '+0.097%', '+0.097%']
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg
import scipy.optimize

from flexnet import analysis
from flexnet.checks.fe.linear import FELinear, solve
from flexnet.checks.fe.model import AXIAL_STIFFNESS_RATIO, ELEMENTS_PER_BEAM
from flexnet.checks.fe.modes import FEZeros, both_roots_hz, fe_zeros, lowest_modes
from flexnet.checks.fe.parts import fe_parts
from flexnet.checks.fe.statics import LOAD_STEPS
from flexnet.errors import ModelError
from flexnet.model.elements import ARC_LENGTH_COEFFICIENT
from flexnet.model.quantities import Units, is_rotation, split_coordinates

if TYPE_CHECKING:
    from flexnet.model.linear import LinearModel
    from flexnet.model.mechanism import Mechanism

__all__ = [
    "BAND_FACTOR",
    "ModeMatch",
    "FrequencyComparison",
    "ZeroComparison",
    "ShiftPoint",
    "coordinate_weights",
    "match_modes",
    "band_edge",
    "lumped_modes",
    "fe_mode_match",
    "channel_zeros",
    "compare_frequencies",
    "compare_zeros",
    "dpfm_axial_shift",
]

#: Zeros count as "in the band" of the lumped model below this factor times
#: its highest natural frequency [-] and below the first FE mode it lacks
#: divided by it; FE modes are paired with the lumped ones up to this factor
#: times the highest lumped frequency.
BAND_FACTOR = 2.0
#: Relative frequency gap below which FE modes count as one repeated mode (for the MAC).
_REPEATED = 1e-6


# --- pairing the modes ---------------------------------------------------------------


def coordinate_weights(mech: Mechanism, coordinates: Iterable[str] | None = None) -> np.ndarray:
    """Mass [kg] of each coordinate's stage, or its inertia [kg m²] for a rotation."""
    weights = []
    for c in mech.coordinates if coordinates is None else coordinates:
        stage, _, axis = c.rpartition(".")
        s = mech.stages[stage]
        weights.append(s.inertia if axis == "theta" else s.mass)
    return np.array(weights, float)


def _span_mac(lumped: np.ndarray, span: np.ndarray, weights: np.ndarray) -> float:
    """lᵀW S (SᵀW S)⁻¹ SᵀW l / lᵀW l: MAC of one lumped shape against the span of FE shapes S."""
    wl = weights * lumped
    projections = span.T @ wl
    return float(
        projections @ np.linalg.solve(span.T @ (weights[:, None] * span), projections) / (lumped @ wl)
    )


@dataclass
class ModeMatch:
    """FE modes paired with the lumped model's modes (:func:`match_modes`).

    Attributes
    ----------
    fe_hz
        The FE frequency paired with each lumped mode [Hz], in lumped order.
    rank
        Index of that FE mode among the FE modes, ascending (0-based).
    mac
        Weighted MAC of each pair [-] (1 = the same shape over the stages).
    unmatched_hz
        The FE modes computed and left unpaired [Hz], ascending: modes the
        lumped model does not have (axial, beam-internal).
    """

    fe_hz: np.ndarray
    rank: np.ndarray
    mac: np.ndarray
    unmatched_hz: np.ndarray


def match_modes(
    lumped_shapes: np.ndarray, fe_shapes: np.ndarray, fe_hz: np.ndarray, weights: np.ndarray
) -> ModeMatch:
    """Pair each lumped mode with one FE mode: the one-to-one pairing of largest
    summed MAC (module notes).

    Parameters
    ----------
    lumped_shapes
        (n_coordinates, n_lumped) lumped mode shapes over the coordinates.
    fe_shapes
        (n_coordinates, n_fe) FE shapes over the same coordinates, n_fe ≥ n_lumped.
    fe_hz
        (n_fe,) FE frequencies [Hz], ascending.
    weights
        (n_coordinates,) stage mass [kg] or inertia [kg m²] of each coordinate.
    """
    n_lumped, n_fe = lumped_shapes.shape[1], fe_shapes.shape[1]
    if n_fe < n_lumped:
        raise ModelError(f"only {n_fe} FE modes to pair with {n_lumped} lumped modes")
    groups = [np.flatnonzero(np.abs(fe_hz - f) <= _REPEATED * f) for f in fe_hz]
    mac = np.array(
        [[_span_mac(lumped_shapes[:, k], fe_shapes[:, g], weights) for g in groups] for k in range(n_lumped)]
    )
    rows, rank = scipy.optimize.linear_sum_assignment(mac, maximize=True)
    rank = rank[np.argsort(rows)]
    unmatched = np.setdiff1d(np.arange(n_fe), rank)
    return ModeMatch(
        fe_hz=fe_hz[rank], rank=rank, mac=mac[np.arange(n_lumped), rank], unmatched_hz=fe_hz[unmatched]
    )


def lumped_modes(model: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies [Hz] and mass-normalized shapes over all coordinates."""
    eigenvalues, vectors = scipy.linalg.eigh(model.K, model.M)
    return np.sqrt(np.clip(eigenvalues, 0, None)) / (2 * np.pi), model.C @ vectors


def fe_mode_match(
    mech: Mechanism, lin: FELinear, lumped_hz: np.ndarray, lumped_shapes: np.ndarray
) -> ModeMatch:
    """The FE modes of ``lin`` (every coordinate's worth, one more, and all up
    to :data:`BAND_FACTOR` × the highest lumped frequency) paired with the
    lumped modes of ``mech``."""
    parts = lin.parts
    w2, shapes = lowest_modes(lin, len(parts.coordinates) + 1, BAND_FACTOR * float(np.max(lumped_hz)))
    rows = lin.index[[parts.coordinates.index(c) for c in mech.coordinates]]
    return match_modes(lumped_shapes, shapes[rows], np.sqrt(w2) / (2 * np.pi), coordinate_weights(mech))


def band_edge(lumped_hz: np.ndarray, match: ModeMatch) -> float:
    """Edge of the band the lumped model describes [Hz] (module notes)."""
    first_lacking = float(np.min(match.unmatched_hz, initial=np.inf))
    return min(BAND_FACTOR * float(np.max(lumped_hz)), first_lacking / BAND_FACTOR)


# --- zeros ---------------------------------------------------------------------------


@dataclass
class ZeroComparison:
    """Lumped against FE zeros of one channel at the operating point, in the
    band the lumped model describes (module notes).

    Attributes
    ----------
    input, output
        Channel names.
    lumped_zeros_hz, lumped_classes
        The lumped model's zeros s/2π in the band [Hz] and their class counts.
    lumped_beyond_band_hz
        The lumped model's zeros beyond the band edge [Hz].
    fe
        The FE zeros (:class:`~flexnet.checks.fe.modes.FEZeros`), split at the same edge.
    """

    input: str
    output: str
    lumped_zeros_hz: np.ndarray
    lumped_classes: dict[str, int]
    lumped_beyond_band_hz: np.ndarray
    fe: FEZeros

    def as_dict(self) -> dict:
        """Plain values for JSON (zeros in Hz)."""
        fe = self.fe
        return {
            "input": self.input,
            "output": self.output,
            "band_edge_hz": fe.band_edge_hz,
            "lumped_cnmp": self.lumped_classes["CNMP"],
            "fe_cnmp": fe.cnmp,
            "lumped_classes": self.lumped_classes,
            "fe_classes": fe.classes,
            "lumped_zeros_hz": self.lumped_zeros_hz,
            "lumped_zeros_beyond_band_hz": self.lumped_beyond_band_hz,
            "fe_zeros_hz": fe.zeros_hz,
            "fe_beam_internal_zeros_hz": fe.internal_zeros_hz,
            "fe_beam_internal_classes": fe.internal_classes,
            "fe_beam_internal_limit_hz": fe.limit_hz,
            "fe_zeros_beyond_limit": fe.beyond_limit,
            "fe_cancelled_zeros_hz": fe.cancelled_hz,
            "fe_condensed": fe.condensed,
        }


def channel_zeros(
    model: LinearModel, lin: FELinear, input: str, output: str, edge_hz: float
) -> ZeroComparison:
    """The zeros of ``input`` → ``output`` of the lumped ``model`` and of the FE
    linearization ``lin`` at the same operating point, split at ``edge_hz`` [Hz]."""
    lumped = analysis.zeros(model, input, output)
    size = np.sqrt(np.abs(lumped.u)) / (2 * np.pi)
    inside = lumped.u[size < edge_hz]
    classes, _ = analysis.classify_u(inside, (2 * np.pi * edge_hz) ** 2)
    beyond = both_roots_hz(lumped.u[size >= edge_hz])
    return ZeroComparison(
        input=input,
        output=output,
        lumped_zeros_hz=both_roots_hz(inside),
        lumped_classes=classes,
        lumped_beyond_band_hz=beyond,
        fe=fe_zeros(lin, input, output, edge_hz),
    )


# --- frequencies ---------------------------------------------------------------------


@dataclass
class FrequencyComparison:
    """Lumped against FE natural frequencies at the operating point.

    Attributes
    ----------
    mechanism
        Mechanism name.
    lumped_hz
        The lumped natural frequencies [Hz], ascending.
    fe_hz
        The FE frequency paired with each lumped mode [Hz] (module notes).
    fe_rank
        Rank of each paired FE mode among the FE modes (1 = lowest).
    relative_difference
        (fe - lumped) / lumped [-], mode by mode.
    mac
        Mass- and inertia-weighted MAC of each pair [-] (1 = same shape; for
        a repeated FE frequency, against the span of the repeated modes).
    next_fe_hz
        The lowest FE mode without a lumped counterpart [Hz] (axial or
        beam-internal; NaN when the FE model has no other mode).
    fe_unpaired_hz
        The FE modes without a lumped counterpart below the highest paired
        one [Hz] (beam-internal modes among the mechanism's).
    band_edge_hz
        Edge of the band the lumped model describes [Hz] (:func:`band_edge`):
        lumped modes above it are beyond what the lumped model can represent.
    displacement_difference
        Largest |FE - lumped| stage displacement at the operating point [m].
    rotation_difference
        Largest |FE - lumped| stage rotation at the operating point [rad]
        (0 when no stage rotates).
    lumped_state, fe_state
        The two operating points (coordinate → m or rad).
    lumped_holding, fe_holding
        Holding forces of the prescriptions (coordinate → N, or N m where a
        moment holds it: ``units``).
    elements_per_beam, axial_stiffness_ratio, steps
        The FE settings used.
    parameters
        The mechanism's parameters (SI).
    beam_mass
        Total beam mass of the FE model [kg] (0: massless beams, condensed model).
    zeros
        The channel's zeros when an input and an output were given.
    units
        The mechanism's units (:class:`flexnet.model.quantities.Units`): which
        prescriptions a moment holds.
    """

    mechanism: str
    lumped_hz: np.ndarray
    fe_hz: np.ndarray
    fe_rank: np.ndarray
    relative_difference: np.ndarray
    mac: np.ndarray
    next_fe_hz: float
    fe_unpaired_hz: np.ndarray
    band_edge_hz: float
    displacement_difference: float
    rotation_difference: float
    lumped_state: dict[str, float]
    fe_state: dict[str, float]
    lumped_holding: dict[str, float]
    fe_holding: dict[str, float]
    elements_per_beam: int
    axial_stiffness_ratio: float
    steps: int
    parameters: dict[str, float] = field(default_factory=dict)
    beam_mass: float = 0.0
    zeros: ZeroComparison | None = None
    units: Units = field(default_factory=Units)

    def as_dict(self) -> dict:
        """Plain values for JSON (frequencies in Hz, displacements in m, forces in N;
        rotations [rad] and holding moments [N m], where there are any, under keys
        of their own beside them: ``lumped_operating_point_rad``,
        ``lumped_holding_moments_n_m``)."""
        data = {
            "mechanism": self.mechanism,
            "lumped_hz": self.lumped_hz,
            "fe_hz": self.fe_hz,
            "fe_rank": self.fe_rank,
            "relative_difference": self.relative_difference,
            "mac": self.mac,
            "next_fe_hz": self.next_fe_hz,
            "fe_unpaired_hz": self.fe_unpaired_hz,
            "band_edge_hz": self.band_edge_hz,
            "displacement_difference_m": self.displacement_difference,
            "rotation_difference_rad": self.rotation_difference,
            **self._by_unit(),
            "elements_per_beam": self.elements_per_beam,
            "axial_stiffness_ratio": self.axial_stiffness_ratio,
            "steps": self.steps,
            "beam_mass_kg": self.beam_mass,
            "parameters": self.parameters,
        }
        if self.zeros is not None:
            data.update(self.zeros.as_dict())
        return data

    def _by_unit(self) -> dict:
        """The operating points and holding forces under keys that name their units:
        translations [m] and forces [N], and, where there are any, rotations [rad]
        and moments [N m] beside them."""
        data = {}
        for model, state in (("lumped", self.lumped_state), ("fe", self.fe_state)):
            translations, rotations = split_coordinates(state)
            data[f"{model}_operating_point_m"] = translations
            if rotations:
                data[f"{model}_operating_point_rad"] = rotations
        for model, holding in (("lumped", self.lumped_holding), ("fe", self.fe_holding)):
            forces, moments = self.units.split_holding(holding)
            data[f"{model}_holding_forces_n"] = forces
            if moments:
                data[f"{model}_holding_moments_n_m"] = moments
        return data


def _largest_difference(a: dict[str, float], b: dict[str, float], names: Iterable[str]) -> float:
    return max((abs(a[c] - b[c]) for c in names), default=0.0)


def compare_frequencies(
    mech: Mechanism,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
    input: str | None = None,
    output: str | None = None,
) -> FrequencyComparison:
    """Lumped (flexnet) against beam-FE natural frequencies at the operating point.

    Parameters
    ----------
    mech
        A mechanism of elements with an FE description (parallelograms,
        DPFMs, beams, springs), bearings and stages that may rotate.
    elements_per_beam, axial_stiffness_ratio
        FE discretization (see :func:`flexnet.checks.fe.build_fe_model`,
        :func:`flexnet.checks.fe.fe_parts`).
    steps
        Load- and displacement-control steps to the operating point.
    input, output
        Also compare the zeros of this channel (both or neither), in the band
        of :func:`band_edge`.

    Returns
    -------
    FrequencyComparison

    Raises
    ------
    FEUnavailableError, FEUnsupportedError, ConvergenceError
    """
    if (input is None) != (output is None):
        raise ModelError("give both an input and an output to compare zeros", file=mech.data.file)
    model = mech.linearize()
    lumped_hz, lumped_shapes = lumped_modes(model)
    lumped_op = mech.operating_point()
    parts = fe_parts(mech, axial_stiffness_ratio)
    state, lin = solve(parts, elements_per_beam, steps)
    match = fe_mode_match(mech, lin, lumped_hz, lumped_shapes)
    top = float(np.max(match.fe_hz))
    rotations = [c for c in mech.coordinates if is_rotation(c)]
    translations = [c for c in mech.coordinates if c not in rotations]
    lumped_state = lumped_op.displacements
    edge = band_edge(lumped_hz, match)
    return FrequencyComparison(
        mechanism=mech.name,
        lumped_hz=lumped_hz,
        fe_hz=match.fe_hz,
        fe_rank=match.rank + 1,
        relative_difference=match.fe_hz / lumped_hz - 1,
        mac=match.mac,
        next_fe_hz=float(match.unmatched_hz[0]) if match.unmatched_hz.size else float("nan"),
        fe_unpaired_hz=match.unmatched_hz[match.unmatched_hz < top],
        band_edge_hz=edge,
        displacement_difference=_largest_difference(state.displacements, lumped_state, translations),
        rotation_difference=_largest_difference(state.displacements, lumped_state, rotations),
        lumped_state=lumped_state,
        fe_state=state.displacements,
        lumped_holding=dict(lumped_op.holding_forces),
        fe_holding=state.holding_forces,
        elements_per_beam=elements_per_beam,
        axial_stiffness_ratio=axial_stiffness_ratio,
        steps=steps,
        parameters=dict(mech.parameters),
        beam_mass=float(sum(b.mass for b in parts.beams)),
        zeros=None if input is None else channel_zeros(model, lin, input, output, edge),
        units=mech.units,
    )


def compare_zeros(
    mech: Mechanism,
    input: str,
    output: str,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
) -> ZeroComparison:
    """Lumped against FE zeros of the channel ``input`` → ``output``
    (:func:`compare_frequencies`'s ``zeros``).

    The lumped zeros come from :func:`flexnet.analysis.zeros`, the FE zeros
    from :func:`flexnet.checks.fe.modes.fe_zeros`, both split at :func:`band_edge`.

    Raises
    ------
    FEUnavailableError, FEUnsupportedError, ConvergenceError
    """
    result = compare_frequencies(mech, elements_per_beam, axial_stiffness_ratio, steps, input, output)
    return result.zeros


# --- the 3/5 arc-length law in a single DPFM -----------------------------------------

_DPFM = """
name: dpfm
parameters:
  L: {length!r}
  k: {stiffness!r}
  push: 0.0
stages:
  P: {{mass: 1.0, label: primary}}
  S: {{mass: 1.0, label: secondary}}
elements:
  - {{type: dpfm, name: m, primary: P, secondary: S, reference: ground, direction: +x, length: L, stiffness: k}}
operating_point:
  prescribed:
    - {{coordinate: P.y, value: push}}
"""


@dataclass(frozen=True)
class ShiftPoint:
    """The secondary stage's axial shift at one transverse push of a DPFM.

    Attributes
    ----------
    push
        Transverse (Y) displacement of the primary stage [m].
    transverse
        FE transverse displacement of the secondary stage, the t of its
        parallelogram to ground [m] (≈ push / 2).
    fe_shift
        FE axial (X) displacement of the secondary stage [m] (negative:
        toward ground).
    law_shift
        The 3/5 law for that parallelogram, -(3/5) t² / L with the FE's t [m].
    lumped_shift
        flexnet's operating point for the secondary stage's X [m].
    """

    push: float
    transverse: float
    fe_shift: float
    law_shift: float
    lumped_shift: float

    @property
    def relative_error(self) -> float:
        """fe_shift / law_shift - 1 [-]: how far beam mechanics departs from the 3/5 law."""
        return self.fe_shift / self.law_shift - 1


def dpfm_axial_shift(
    push_fractions: Iterable[float],
    length: float = 0.0475,
    stiffness: float = 8826.0,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    steps: int = LOAD_STEPS,
) -> list[ShiftPoint]:
    """Axial (X) shift of a DPFM's secondary stage under a Y push of its primary.

    The DPFM runs primary P → secondary S along +x and S → ground along -x
    (docs/theory.md §2); P is pushed to Y = push by displacement control with
    its X free, and the 3/5 law of the S → ground parallelogram predicts
    X_S = -(3/5) t²/L with t = Y_S.

    Parameters
    ----------
    push_fractions
        Pushes of the primary stage as fractions of L [-], each > 0.
    length
        Beam length L [m] (Table 3: 47.5 mm).
    stiffness
        Transverse stiffness of each parallelogram [N/m] (Table 3 with the
        plate modulus: 8826 N/m).
    elements_per_beam, steps
        FE discretization and displacement-control steps.

    Returns
    -------
    list of ShiftPoint
    """
    from flexnet.model.mechanism import loads

    base = loads(_DPFM.format(length=float(length), stiffness=float(stiffness)), name="dpfm")
    points = []
    for fraction in push_fractions:
        mech = base.with_parameters(push=float(fraction) * length)
        state, _ = solve(fe_parts(mech), elements_per_beam, steps)
        t = state.displacements["S.y"]
        law = -ARC_LENGTH_COEFFICIENT * t * t / length
        lumped = mech.operating_point().displacements["S.x"]
        points.append(ShiftPoint(float(fraction) * length, t, state.displacements["S.x"], law, lumped))
    return points
