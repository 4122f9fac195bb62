"""Is out-of-plane motion negligible?  The modes and zeros of a mechanism in space
against its planar twin, over a workspace.

For a mechanism in space (``space: 3d``, e.g. ``mechanisms/xy_stage_3d.yaml``)
at each operating point of a stroke path this study

* classifies every mode as in-plane or out-of-plane by the share of its
  kinetic energy in the coordinates z, rx, ry (:func:`classify_modes`), and
  lists the first out-of-plane modes and what moves in them;
* computes the zeros and classes of the in-plane channels (``Fx → Xms``,
  ``Fy → Yms``) with :func:`flexnet.analysis.zeros`, beside those of the planar
  twin (``mechanisms/xy_stage_beams.yaml``) at the same point, with the planar
  twin's default sub-elements and with the spatial file's;
* builds, from the :class:`~flexnet.model.linear.LinearModel`, an actuator
  tilted out of the plane (:func:`tilted_input`) and a sensor above the
  stage's reference point (:func:`sensor_row`), alone and together, and tells
  how far every zero moves [Hz] and which zeros and classes are new
  (:func:`perturbed_zeros`).

The CNMP band it is compared with is that of the planar files' zeros at the
same points (:attr:`OutOfPlaneStudy.band_hz`).  Units: SI throughout;
frequencies in Hz, strokes as fractions of the beam length L, angles in rad,
offsets in m.  ``benchmarks/out_of_plane_study.py`` runs it on xy_stage_3d and
caches the result (docs/beyond-the-paper.md, "Is out-of-plane motion negligible?").
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from os import PathLike

import numpy as np
from scipy.optimize import linear_sum_assignment

from flexnet import analysis
from flexnet.format.library import resolve
from flexnet.format.source import read_yaml
from flexnet.model.elements import element_type
from flexnet.model.graph import build
from flexnet.model.linear import LinearModel
from flexnet.model.mechanism import Mechanism, load, validate_file

__all__ = [
    "OUT_OF_PLANE",
    "OUT_OF_PLANE_SHARE",
    "TILT_RAD",
    "OFFSET_M",
    "MATCH_HZ",
    "NEAR_HZ",
    "Channel",
    "XY_CHANNELS",
    "ModeClasses",
    "ZeroChange",
    "ChannelResult",
    "PointResult",
    "OutOfPlaneStudy",
    "load_with_segments",
    "classify_modes",
    "tilted_input",
    "sensor_row",
    "with_channel",
    "perturbed_zeros",
    "cnmp_zeros_hz",
    "study_point",
    "out_of_plane_study",
    "PerturbationFindings",
    "CaseFindings",
    "case_findings",
]

#: The coordinates of motion out of the plane z = 0 (the suffixes of ``STAGE.z`` …).
OUT_OF_PLANE = ("z", "rx", "ry")
#: A mode is out of plane when more than this share of its kinetic energy is in z, rx, ry.
OUT_OF_PLANE_SHARE = 0.5
#: The actuator's tilt out of the plane [rad]: 1°.
TILT_RAD = float(np.deg2rad(1.0))
#: The sensor's height above the stage's reference point [m]: 1 mm.
OFFSET_M = 1e-3
#: Two zeros closer than this [Hz] (after matching) are the same zero moved.
MATCH_HZ = 1.0
#: The zeros that matter for control lie below this [Hz]: the in-plane DPFM modes
#: near 150 Hz and the first out-of-plane modes (:attr:`ZeroChange.near_shift_hz`).
NEAR_HZ = 500.0

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Channel:
    """An in-plane channel and what its tilted actuator and offset sensor need.

    Attributes
    ----------
    input, output
        The channel's input (a force along ``direction``) and output (the
        stage's displacement along ``direction``) [N → m].
    across
        The input of a force on the same stage along +z [N]: the share of the
        tilted actuator that leaves the plane.
    direction
        The unit direction of the input force and of the measured motion [-].
    translations, rotations
        The stage's outputs along x, y, z [m] and about x, y, z [rad], from which
        a sensor off the reference point is built (:func:`sensor_row`).
    """

    input: str
    output: str
    across: str
    direction: tuple[float, float, float]
    translations: tuple[str, str, str] = ("Xms", "Yms", "Zms")
    rotations: tuple[str, str, str] = ("rxms", "ryms", "yaw")


#: The in-plane channels of mechanisms/xy_stage_3d.yaml.
XY_CHANNELS = (
    Channel("Fx", "Xms", "Fxz", (1.0, 0.0, 0.0)),
    Channel("Fy", "Yms", "Fyz", (0.0, 1.0, 0.0)),
)


# ------------------------------------------------------------------ loading
def load_with_segments(path: str | PathLike, segments: int | None = None, **parameters) -> Mechanism:
    """:func:`flexnet.load` with every real beam of the file (``beam`` entries and
    ``model: beams`` flexures) given ``segments`` sub-elements (None: the file's).

    Fewer sub-elements trade accuracy (1/N², docs/theory.md, section 16) for
    speed where only trends or regression checks are needed.
    """
    if segments is None:
        return load(path, **parameters)
    data, lines = read_yaml(resolve(path))
    data = copy.deepcopy(data)
    for entry in data.get("elements", []):
        fields = element_type(entry.get("type")).spec.model_fields
        if "segments" in fields and ("model" not in fields or entry.get("model") == "beams"):
            entry["segments"] = int(segments)
    spec = validate_file(data, lines, str(path))
    return Mechanism(build(spec, parameters, lines, str(path)), spec, parameters)


# ------------------------------------------------------------------ modes
@dataclass
class ModeClasses:
    """The modes of a linear model, each in plane or out of plane.

    Attributes
    ----------
    frequencies_hz
        Natural frequencies [Hz], ascending.
    out_of_plane_share
        Share of each mode's kinetic energy φᵀMφ in the coordinates z, rx, ry [-].
    out_of_plane
        Whether the share exceeds :data:`OUT_OF_PLANE_SHARE`.
    what_moves
        Per mode, the coordinates carrying most of its kinetic energy, e.g.
        ``"ms.z 61 %, yb.z 13 %, yt.z 13 %"``.
    """

    frequencies_hz: np.ndarray
    out_of_plane_share: np.ndarray
    out_of_plane: np.ndarray
    what_moves: list[str]

    def first_out_of_plane(self, count: int = 3) -> list[int]:
        """The 0-based indices of the first ``count`` out-of-plane modes."""
        return [int(i) for i in np.flatnonzero(self.out_of_plane)[:count]]


def _what_moves(names: list[str], energy: np.ndarray, count: int = 3) -> str:
    """The ``count`` coordinates of largest energy share (5 % or more), e.g. ``"ms.z 61 %"``."""
    order = np.argsort(-energy)[:count]
    return ", ".join(f"{names[i]} {100 * energy[i]:.0f} %" for i in order if energy[i] >= 0.05)


def classify_modes(model: LinearModel, threshold: float = OUT_OF_PLANE_SHARE) -> ModeClasses:
    """Classify the modes of ``model`` by where their kinetic energy is.

    The kinetic energy of a mass-normalized mode φ, φᵀMφ = 1, is split over the
    independent coordinates as eᵢ = φᵢ (Mφ)ᵢ; the share of a mode out of the
    plane is the sum of eᵢ over the coordinates ``STAGE.z``, ``.rx``, ``.ry``.
    For lumped stages the split is exact at rest, where M couples no in-plane
    coordinate with an out-of-plane one (an inertia at rest in principal axes
    along x, y, z), and to the stages' rotations squared at an operating point.

    Parameters
    ----------
    model
        A linear model of a mechanism in space (coordinates over independent).
    threshold
        Share [-] above which a mode is out of plane.
    """
    m = analysis.modes(model)
    energy = m.shapes * (model.M @ m.shapes)
    energy = energy / energy.sum(axis=0)
    names = list(model.independent)
    rows = [i for i, name in enumerate(names) if name.rsplit(".", 1)[-1] in OUT_OF_PLANE]
    share = energy[rows].sum(axis=0) if rows else np.zeros(m.frequencies_hz.size)
    moves = [_what_moves(names, energy[:, k]) for k in range(energy.shape[1])]
    return ModeClasses(np.asarray(m.frequencies_hz), share, share > threshold, moves)


# ------------------------------------------------------------------ channels
def tilted_input(model: LinearModel, input: str, across: str, angle_rad: float = TILT_RAD) -> np.ndarray:
    """The input vector of an actuator ``input`` turned by ``angle_rad`` toward +z.

    A force of 1 N along (cos α) d + (sin α) z on the same stage, d the
    in-plane direction of ``input``: Q = cos α Q_input + sin α Q_across, with
    ``across`` the input of a force along +z on that stage [-].
    """
    return np.cos(angle_rad) * model.input_vector(input) + np.sin(angle_rad) * model.input_vector(across)


def sensor_row(
    model: LinearModel,
    direction: Sequence[float],
    offset_m: Sequence[float],
    translations: Sequence[str] = ("Xms", "Yms", "Zms"),
    rotations: Sequence[str] = ("rxms", "ryms", "yaw"),
) -> np.ndarray:
    """The output row of a sensor that reads, along ``direction``, the displacement
    of the point ``offset_m`` [m] from a stage's reference point.

    The point moves by δu + δw × o (δu the stage's translation, δw its small
    rotation, o the offset), so d·(δu + δw × o) = d·δu + (o × d)·δw: with
    o = (0, 0, h), a sensor along x reads δx + h δry and one along y reads
    δy − h δrx.  ``translations`` and ``rotations`` name the stage's outputs
    along and about x, y, z; only those with a nonzero weight are needed.
    """
    d = np.asarray(direction, float)
    moment = np.cross(np.asarray(offset_m, float), d)
    row = np.zeros(model.dof)
    for names, weights in ((translations, d), (rotations, moment)):
        for name, weight in zip(names, weights, strict=True):
            if weight != 0.0:
                row = row + weight * model.output_row(name)
    return row


def with_channel(
    model: LinearModel, input: str, vector: np.ndarray, output: str, row: np.ndarray
) -> LinearModel:
    """A copy of ``model`` with an input ``input`` of vector Q and an output
    ``output`` of row c added (or replaced), for :func:`flexnet.analysis.zeros`."""
    return replace(
        model,
        inputs={**model.inputs, input: np.asarray(vector, float)},
        outputs={**model.outputs, output: np.asarray(row, float)},
    )


def cnmp_zeros_hz(z: analysis.ChannelZeros) -> list[complex]:
    """The CNMP zeros of a channel in the first quadrant, s/2π [Hz], by frequency."""
    s = z.zeros_hz
    return [complex(v) for v in np.sort_complex(s[(s.real > 0) & (s.imag > 0)])] if z.has_cnmp else []


# ------------------------------------------------------------------ zeros
@dataclass
class ZeroChange:
    """How the zeros of a channel change when its actuator or sensor changes.

    Attributes
    ----------
    perturbation
        What changed: ``"tilted actuator"``, ``"offset sensor"`` or ``"both"``.
    classes
        Zero counts per class of the changed channel (:func:`flexnet.analysis.zeros`).
    class_change
        ``classes`` minus the nominal channel's, per class (0 where unchanged).
    cnmp_zeros_hz
        The changed channel's CNMP zeros in the first quadrant, s/2π [Hz].
    cnmp_shift_hz
        Largest distance |Δs|/2π [Hz] a nominal CNMP zero moved (None: none).
    largest_shift_hz, largest_shift_at_hz
        Largest distance [Hz] any nominal zero moved, and where that zero is [Hz].
    near_shift_hz
        Largest distance [Hz] a nominal zero below :data:`NEAR_HZ` moved.
    new_zeros_hz
        Zeros of the changed channel with no nominal counterpart, one per zero
        u = s², s/2π in the first quadrant [Hz].
    new_zero_labels
        Their classes in u (``MMP``, ``RMP/RNMP``, ``quartet``, ``indeterminate``).
    new_zero_pole_hz
        Per new zero, the distance |s/2π − j fᵢ| [Hz] to the nearest natural frequency fᵢ.
    lost_zeros_hz
        Nominal zeros with no counterpart in the changed channel [Hz].
    """

    perturbation: str
    classes: dict[str, int]
    class_change: dict[str, int]
    cnmp_zeros_hz: list[complex]
    cnmp_shift_hz: float | None
    largest_shift_hz: float
    largest_shift_at_hz: float
    near_shift_hz: float
    new_zeros_hz: list[complex] = field(default_factory=list)
    new_zero_labels: list[str] = field(default_factory=list)
    new_zero_pole_hz: list[float] = field(default_factory=list)
    lost_zeros_hz: list[complex] = field(default_factory=list)


def _roots_hz(z: analysis.ChannelZeros) -> np.ndarray:
    """One s/2π [Hz] per zero u = s² of the channel, in the first quadrant
    (Re ≥ 0, Im ≥ 0): j f for an MMP pair, σ for a real pair, the CNMP member
    of a quartet (listed once for u and once for ū)."""
    s = np.sqrt(np.asarray(z.u, complex)) / (2 * np.pi)
    return s.real + 1j * np.abs(s.imag)


def _match(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, j) of zeros a[i] ↔ b[j] [Hz] that are the same zero moved: the
    assignment of least total distance, pairs farther than max(MATCH_HZ, 1 % of
    the frequency) left unpaired."""
    if a.size == 0 or b.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    distance = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(distance)
    keep = distance[i, j] <= np.maximum(MATCH_HZ, 0.01 * np.abs(a[i]))
    return i[keep], j[keep]


def _shifts(
    nominal: np.ndarray, changed: np.ndarray, i: np.ndarray, j: np.ndarray, where: np.ndarray
) -> tuple[float | None, float]:
    """Largest |Δ| [Hz] over the matched nominal zeros selected by ``where`` (None if none)."""
    sel = where[i]
    if not sel.any():
        return None, float("nan")
    moved = np.abs(changed[j[sel]] - nominal[i[sel]])
    k = int(np.argmax(moved))
    return float(moved[k]), float(abs(nominal[i[sel]][k]))


def perturbed_zeros(
    nominal: analysis.ChannelZeros, changed: analysis.ChannelZeros, perturbation: str
) -> ZeroChange:
    """Compare the zeros of a changed channel with those of the nominal one.

    Zeros are matched in Hz (√u/2π, one per zero u = s²) by the assignment of
    least total distance; a zero of the changed channel without a partner
    within max(1 Hz, 1 %) is new, a nominal zero without one is lost.
    """
    a, b = _roots_hz(nominal), _roots_hz(changed)
    i, j = _match(a, b)
    cnmp = np.array([label == "quartet" for label in nominal.labels], bool)
    cnmp_shift, _ = _shifts(a, b, i, j, cnmp)
    largest, at = _shifts(a, b, i, j, np.ones(a.size, bool))
    near, _ = _shifts(a, b, i, j, np.abs(a) < NEAR_HZ)
    new = np.setdiff1d(np.arange(b.size), j)
    lost = np.setdiff1d(np.arange(a.size), i)
    poles = np.asarray(changed.frequencies_hz, float)
    return ZeroChange(
        perturbation=perturbation,
        classes=dict(changed.classes),
        class_change={k: changed.classes[k] - nominal.classes.get(k, 0) for k in changed.classes},
        cnmp_zeros_hz=cnmp_zeros_hz(changed),
        cnmp_shift_hz=cnmp_shift,
        largest_shift_hz=0.0 if largest is None else largest,
        largest_shift_at_hz=at,
        near_shift_hz=0.0 if near is None else near,
        new_zeros_hz=[complex(v) for v in b[new]],
        new_zero_labels=[changed.labels[k] for k in new],
        new_zero_pole_hz=[float(np.min(np.abs(b[k] - 1j * poles))) for k in new],
        lost_zeros_hz=[complex(v) for v in a[lost]],
    )


# ------------------------------------------------------------------ one point
@dataclass
class ChannelResult:
    """An in-plane channel of the spatial model beside the planar twin's, at one point.

    Attributes
    ----------
    input, output
        The channel [N → m].
    classes, cnmp_zeros_hz
        Zero counts per class and CNMP zeros s/2π [Hz] (first quadrant) of the spatial model.
    planar_classes, planar_cnmp_zeros_hz
        The same for the planar twin with its own (default) sub-elements.
    planar_same_segments_classes, planar_same_segments_cnmp_zeros_hz
        The planar twin with the spatial file's sub-elements per beam (None: not computed).
    ideal_classes, ideal_cnmp_zeros_hz
        The same for the paper's ideal model (``mechanisms/xy_stage.yaml``; None: not computed).
    cnmp_difference_hz
        Largest |Δs|/2π [Hz] between the spatial model's CNMP zeros and the planar
        twin's at the same sub-elements (None when either has none or they differ in number).
    out_of_plane_residue
        Largest |residue| of an out-of-plane mode over the largest any mode could
        have (‖c·Φ‖‖ΦᵀQ‖) [-]: 0 to roundoff when the mechanism is symmetric about its mid-plane.
    perturbations
        The tilted actuator, the offset sensor and both (:class:`ZeroChange`).
    """

    input: str
    output: str
    classes: dict[str, int]
    cnmp_zeros_hz: list[complex]
    planar_classes: dict[str, int]
    planar_cnmp_zeros_hz: list[complex]
    planar_same_segments_classes: dict[str, int] | None
    planar_same_segments_cnmp_zeros_hz: list[complex] | None
    ideal_classes: dict[str, int] | None
    ideal_cnmp_zeros_hz: list[complex] | None
    cnmp_difference_hz: float | None
    out_of_plane_residue: float
    perturbations: list[ZeroChange]


@dataclass
class PointResult:
    """The spatial model at one operating point.

    Attributes
    ----------
    case
        The name of the parameter case (e.g. ``"nominal"``, ``"table2"``).
    stroke
        The stroke parameter's value (Ymso: the motion stage's y as a fraction of L) [-].
    parameters
        Every parameter set for this point (SI, fractions for deviations).
    modes
        All modes, classified (:class:`ModeClasses`).
    first_out_of_plane_hz, first_out_of_plane_what
        The first out-of-plane modes [Hz] and what moves in each.
    channels
        The in-plane channels (:class:`ChannelResult`).
    seconds
        Wall time of this point [s].
    """

    case: str
    stroke: float
    parameters: dict[str, float]
    modes: ModeClasses
    first_out_of_plane_hz: list[float]
    first_out_of_plane_what: list[str]
    channels: list[ChannelResult]
    seconds: float


def _out_of_plane_residue(model: LinearModel, channel: Channel, classes: ModeClasses) -> float:
    """Largest |residue| of an out-of-plane mode over ‖c·Φ‖‖ΦᵀQ‖ [-]."""
    m = analysis.modes(model)
    obs = model.output_row(channel.output) @ m.shapes
    ctrl = m.shapes.T @ model.input_vector(channel.input)
    scale = max(float(np.linalg.norm(obs) * np.linalg.norm(ctrl)), np.finfo(float).tiny)
    residue = np.abs(obs * ctrl)[classes.out_of_plane]
    return float(residue.max(initial=0.0) / scale)


def _perturbations(
    model: LinearModel, channel: Channel, nominal: analysis.ChannelZeros, tilt_rad: float, offset_m: float
) -> list[ZeroChange]:
    """The channel's zeros with its actuator tilted, its sensor offset along +z, and both."""
    Q = tilted_input(model, channel.input, channel.across, tilt_rad)
    c = sensor_row(model, channel.direction, (0.0, 0.0, offset_m), channel.translations, channel.rotations)
    Q0, c0 = model.input_vector(channel.input), model.output_row(channel.output)
    out = []
    for name, vector, row in (("tilted actuator", Q, c0), ("offset sensor", Q0, c), ("both", Q, c)):
        changed = with_channel(model, "_input", vector, "_output", row)
        out.append(perturbed_zeros(nominal, analysis.zeros(changed, "_input", "_output"), name))
    return out


def _largest_difference(a: list[complex], b: list[complex] | None) -> float | None:
    """Largest |a − b| [Hz] of two equally long lists of zeros, sorted (None otherwise)."""
    if not a or not b or len(a) != len(b):
        return None
    return float(np.max(np.abs(np.sort_complex(np.array(a)) - np.sort_complex(np.array(b)))))


def _channel(
    model: LinearModel, planar: Sequence[LinearModel | None], channel: Channel, classes: ModeClasses, options
) -> ChannelResult:
    """One channel at one point; ``planar``: the planar twin with its own and with
    the spatial file's sub-elements, and the ideal model (the last two may be None)."""
    z = analysis.zeros(model, channel.input, channel.output)
    planar_z = [None if p is None else analysis.zeros(p, channel.input, channel.output) for p in planar]
    same, ideal = planar_z[1], planar_z[2]
    cnmp = cnmp_zeros_hz(z)
    same_cnmp = None if same is None else cnmp_zeros_hz(same)
    return ChannelResult(
        input=channel.input,
        output=channel.output,
        classes=dict(z.classes),
        cnmp_zeros_hz=cnmp,
        planar_classes=dict(planar_z[0].classes),
        planar_cnmp_zeros_hz=cnmp_zeros_hz(planar_z[0]),
        planar_same_segments_classes=None if same is None else dict(same.classes),
        planar_same_segments_cnmp_zeros_hz=same_cnmp,
        ideal_classes=None if ideal is None else dict(ideal.classes),
        ideal_cnmp_zeros_hz=None if ideal is None else cnmp_zeros_hz(ideal),
        cnmp_difference_hz=_largest_difference(cnmp, same_cnmp),
        out_of_plane_residue=_out_of_plane_residue(model, channel, classes),
        perturbations=_perturbations(model, channel, z, options["tilt_rad"], options["offset_m"]),
    )


def study_point(
    model: LinearModel,
    planar: Sequence[LinearModel | None],
    channels: Sequence[Channel] = XY_CHANNELS,
    *,
    case: str = "nominal",
    stroke: float = 0.0,
    parameters: dict[str, float] | None = None,
    tilt_rad: float = TILT_RAD,
    offset_m: float = OFFSET_M,
    threshold: float = OUT_OF_PLANE_SHARE,
    count: int = 3,
) -> PointResult:
    """The modes and channels of the spatial ``model`` at one operating point.

    Parameters
    ----------
    model
        The spatial mechanism's linear model at the point.
    planar
        At the same point: the planar twin's model with its own sub-elements,
        with the spatial file's (or None), and the ideal model's (or None).
    channels
        The in-plane channels and their tilted-actuator and offset-sensor data.
    case, stroke, parameters
        Labels of the point (stroke as a fraction of L).
    tilt_rad, offset_m
        The actuator's tilt toward +z [rad]; the sensor's height above the reference point [m].
    threshold, count
        Energy share [-] above which a mode is out of plane; how many such modes to list.
    """
    started = time.perf_counter()
    classes = classify_modes(model, threshold)
    first = classes.first_out_of_plane(count)
    options = {"tilt_rad": tilt_rad, "offset_m": offset_m}
    padded = list(planar) + [None] * (3 - len(planar))
    return PointResult(
        case=case,
        stroke=float(stroke),
        parameters=dict(parameters or {}),
        modes=classes,
        first_out_of_plane_hz=[float(classes.frequencies_hz[k]) for k in first],
        first_out_of_plane_what=[classes.what_moves[k] for k in first],
        channels=[_channel(model, padded, ch, classes, options) for ch in channels],
        seconds=time.perf_counter() - started,
    )


# ------------------------------------------------------------------ the study
@dataclass
class OutOfPlaneStudy:
    """Out-of-plane modes and in-plane zeros of a mechanism in space over a stroke path.

    Attributes
    ----------
    path, planar_path, ideal_path
        The spatial file, its planar twin and the ideal model (or None).
    parameter
        The stroke parameter (Ymso: the motion stage's y as a fraction of L).
    strokes
        Its values [-].
    cases
        Name → parameters set besides the stroke (SI; fractions for mass deviations).
    points
        One :class:`PointResult` per case and stroke, case by case.
    segments, planar_segments
        Sub-elements per leaf of the spatial model and of the planar twin as shipped.
    tilt_rad, offset_m, threshold
        Actuator tilt [rad], sensor height [m], out-of-plane energy share [-].
    band_hz
        The CNMP band [Hz]: the lowest and highest Im s/2π of the CNMP zeros of
        the planar twin and of the ideal model over every point and channel (None: none).
    band_sources
        The same per model (``"planar"``, ``"ideal"``).
    elapsed_s
        Wall time of the study [s].
    """

    path: str
    planar_path: str
    ideal_path: str | None
    parameter: str
    strokes: list[float]
    cases: dict[str, dict[str, float]]
    points: list[PointResult]
    segments: int
    planar_segments: int
    tilt_rad: float
    offset_m: float
    threshold: float
    band_hz: tuple[float, float] | None
    band_sources: dict[str, tuple[float, float] | None]
    elapsed_s: float

    def case_points(self, case: str) -> list[PointResult]:
        """The points of one case, by stroke."""
        return [p for p in self.points if p.case == case]

    def first_out_of_plane_hz(self, case: str) -> np.ndarray:
        """The first out-of-plane modes [Hz] of one case, (strokes × count), NaN-padded."""
        rows = [p.first_out_of_plane_hz for p in self.case_points(case)]
        width = max((len(r) for r in rows), default=0)
        return np.array([r + [np.nan] * (width - len(r)) for r in rows], float)


def _segments_of(mech: Mechanism) -> int:
    """The largest sub-element count of the mechanism's beams (0 without beams)."""
    return max((int(getattr(e, "segments", 0)) for e in mech.elements), default=0)


def _band(points: list[PointResult]) -> dict[str, tuple[float, float] | None]:
    """The lowest and highest Im s/2π [Hz] of the planar twin's and the ideal model's CNMP zeros."""
    found: dict[str, list[float]] = {"planar": [], "ideal": []}
    for point in points:
        for ch in point.channels:
            found["planar"] += [z.imag for z in ch.planar_cnmp_zeros_hz]
            found["ideal"] += [z.imag for z in ch.ideal_cnmp_zeros_hz or []]
    return {k: (float(min(v)), float(max(v))) if v else None for k, v in found.items()}


def _union(bands: dict[str, tuple[float, float] | None]) -> tuple[float, float] | None:
    """The band [Hz] that covers every known band."""
    known = [b for b in bands.values() if b is not None]
    return (min(b[0] for b in known), max(b[1] for b in known)) if known else None


@dataclass
class _Models:
    """The four mechanisms of one case: spatial, planar (own and spatial sub-elements), ideal."""

    spatial: Mechanism
    planar: Mechanism
    planar_same: Mechanism | None
    ideal: Mechanism | None


def _case_models(path, planar_path, ideal_path, segments, same_segments: bool, params: dict) -> _Models:
    """The mechanisms of one case, built once (the strokes only move their operating points)."""
    spatial = load_with_segments(path, segments, **params)
    n = _segments_of(spatial)
    return _Models(
        spatial=spatial,
        planar=load(planar_path, **params),
        planar_same=load_with_segments(planar_path, n, **params) if same_segments else None,
        ideal=load(ideal_path, **params) if ideal_path is not None else None,
    )


def _case_points(
    models: _Models, name: str, params: dict, strokes, parameter: str, options, progress
) -> list[PointResult]:
    """Every stroke of one case; the spatial operating points warm-start Newton from the previous one."""
    points, op = [], None
    for stroke in strokes:
        started = time.perf_counter()
        op = models.spatial.operating_point_at(op, **{parameter: float(stroke)})
        model = models.spatial.linearize(operating_point=op)
        at = {parameter: float(stroke)}
        planar = [
            None if m is None else m.with_parameters(**at).linearize()
            for m in (models.planar, models.planar_same, models.ideal)
        ]
        point = study_point(model, planar, case=name, stroke=stroke, parameters={**params, **at}, **options)
        point.seconds = time.perf_counter() - started
        points.append(point)
        progress(
            f"{name}: {parameter} = {stroke:.4g}, first out-of-plane modes {point.first_out_of_plane_hz}"
        )
    return points


def out_of_plane_study(
    path: str | PathLike,
    planar_path: str | PathLike,
    strokes: Sequence[float],
    cases: dict[str, dict[str, float]] | None = None,
    *,
    parameter: str = "Ymso",
    ideal_path: str | PathLike | None = None,
    channels: Sequence[Channel] = XY_CHANNELS,
    segments: int | None = None,
    same_segments: bool = True,
    tilt_rad: float = TILT_RAD,
    offset_m: float = OFFSET_M,
    threshold: float = OUT_OF_PLANE_SHARE,
    progress: Progress | None = None,
) -> OutOfPlaneStudy:
    """Run the study on a spatial file and its planar twin over ``strokes``.

    Parameters
    ----------
    path, planar_path, ideal_path
        The spatial mechanism (``mechanisms/xy_stage_3d.yaml``), its planar twin
        (``xy_stage_beams``) and optionally the ideal model (``xy_stage``), with
        the same stroke and case parameters.
    strokes
        Values of ``parameter`` [-], which must act on the operating point only
        (Ymso, a prescribed displacement, does): each case's points are solved
        along the path, Newton starting from the previous one.
    cases
        Name → parameters (default ``{"nominal": {}}``), e.g. Table 2's mass deviations.
    channels, tilt_rad, offset_m, threshold
        As :func:`study_point`.
    segments
        Sub-elements per leaf of the spatial model (None: the file's, 24 by default).
    same_segments
        Also compute the planar twin with the spatial model's sub-elements.
    progress
        Called with a line of text after each point.
    """
    started = time.perf_counter()
    cases = cases or {"nominal": {}}
    step = progress or (lambda message: None)
    options = {"channels": channels, "tilt_rad": tilt_rad, "offset_m": offset_m, "threshold": threshold}
    points, counts = [], (0, 0)
    for name, params in cases.items():
        models = _case_models(path, planar_path, ideal_path, segments, same_segments, params)
        counts = (_segments_of(models.spatial), _segments_of(models.planar))
        points += _case_points(models, name, params, strokes, parameter, options, step)
    bands = _band(points)
    return OutOfPlaneStudy(
        path=str(path),
        planar_path=str(planar_path),
        ideal_path=None if ideal_path is None else str(ideal_path),
        parameter=parameter,
        strokes=[float(s) for s in strokes],
        cases={k: dict(v) for k, v in cases.items()},
        points=points,
        segments=counts[0],
        planar_segments=counts[1],
        band_hz=_union(bands),
        band_sources=bands,
        elapsed_s=time.perf_counter() - started,
        **{k: v for k, v in options.items() if k != "channels"},
    )


# ------------------------------------------------------------------ findings
@dataclass
class PerturbationFindings:
    """What one change of actuator or sensor does over a case's points and channels.

    Attributes
    ----------
    perturbation
        ``"tilted actuator"``, ``"offset sensor"`` or ``"both"``.
    cnmp_shift_hz
        Largest distance [Hz] a CNMP zero moved (None: no CNMP zero).
    near_shift_hz
        Largest distance [Hz] a zero below :data:`NEAR_HZ` moved.
    new_zeros_near
        Most new zeros below :data:`NEAR_HZ` at one point and channel.
    new_zero_pole_near_hz
        Largest distance [Hz] of such a new zero from the nearest natural frequency.
    new_cnmp
        New CNMP zeros: ``(input, output, stroke, s/2π [Hz])`` for each new quartet.
    class_changes
        Every class change seen: ``{"Fx→Xms": {"MMP": +38, ...}}`` at the point of largest change.
    """

    perturbation: str
    cnmp_shift_hz: float | None
    near_shift_hz: float
    new_zeros_near: int
    new_zero_pole_near_hz: float
    new_cnmp: list[tuple[str, str, float, complex]]
    class_changes: dict[str, dict[str, int]]


@dataclass
class CaseFindings:
    """The study's answers for one case over its strokes.

    Attributes
    ----------
    case
        The case's name.
    first_out_of_plane_hz
        The first out-of-plane mode [Hz] at the first and at the last stroke.
    lowest_out_of_plane_hz, lowest_at_stroke, what_moves
        The lowest first out-of-plane mode over the strokes [Hz], where [-], what moves.
    band_margin_hz
        ``lowest_out_of_plane_hz`` minus the CNMP band's upper edge [Hz].
    cnmp_agree, cnmp_agree_same_segments
        Per channel ``"Fx→Xms"``: (points where the spatial model's CNMP count equals
        the planar twin's, points), with the twin's own and with the spatial sub-elements.
    largest_cnmp_difference_hz
        Largest |Δs|/2π [Hz] between spatial and planar CNMP zeros at equal sub-elements.
    largest_out_of_plane_residue
        Largest relative residue of an out-of-plane mode in an in-plane channel [-].
    perturbations
        :class:`PerturbationFindings` by perturbation.
    """

    case: str
    first_out_of_plane_hz: tuple[float, float]
    lowest_out_of_plane_hz: float
    lowest_at_stroke: float
    what_moves: str
    band_margin_hz: float | None
    cnmp_agree: dict[str, tuple[int, int]]
    cnmp_agree_same_segments: dict[str, tuple[int, int]]
    largest_cnmp_difference_hz: float | None
    largest_out_of_plane_residue: float
    perturbations: dict[str, PerturbationFindings]


def _agree(points: list[PointResult], planar: str) -> dict[str, tuple[int, int]]:
    """Per channel, (points where the spatial CNMP count equals ``planar``'s, points compared)."""
    out: dict[str, tuple[int, int]] = {}
    for k, ch in enumerate(points[0].channels):
        pairs = [(p.channels[k].classes["CNMP"], getattr(p.channels[k], planar)) for p in points]
        same = sum(a == b["CNMP"] for a, b in pairs if b is not None)
        out[f"{ch.input}→{ch.output}"] = (same, sum(b is not None for _, b in pairs))
    return out


def _perturbation_findings(points: list[PointResult], index: int) -> PerturbationFindings:
    """The ``index``-th perturbation of every channel at every point, summed up."""
    cnmp, near, count, pole, new, changes = [], [0.0], [0], [0.0], [], {}
    for p in points:
        for ch in p.channels:
            z = ch.perturbations[index]
            cnmp += [] if z.cnmp_shift_hz is None else [z.cnmp_shift_hz]
            near.append(z.near_shift_hz)
            close = [k for k, s in enumerate(z.new_zeros_hz) if abs(s) < NEAR_HZ]
            count.append(len(close))
            pole += [z.new_zero_pole_hz[k] for k in close]
            quartets = [s for s, label in zip(z.new_zeros_hz, z.new_zero_labels) if label == "quartet"]
            new += [(ch.input, ch.output, p.stroke, s) for s in quartets if s.imag > 0 and s.real > 0]
            key = f"{ch.input}→{ch.output}"
            size = sum(abs(v) for v in z.class_change.values())
            if size >= sum(abs(v) for v in changes.get(key, {}).values()):
                changes[key] = dict(z.class_change)
    return PerturbationFindings(
        perturbation=points[0].channels[0].perturbations[index].perturbation,
        cnmp_shift_hz=max(cnmp) if cnmp else None,
        near_shift_hz=max(near),
        new_zeros_near=max(count),
        new_zero_pole_near_hz=max(pole),
        new_cnmp=new,
        class_changes=changes,
    )


def case_findings(study: OutOfPlaneStudy, case: str) -> CaseFindings:
    """The answers of ``study`` for one of its cases (:class:`CaseFindings`)."""
    points = study.case_points(case)
    first = [p.first_out_of_plane_hz[0] if p.first_out_of_plane_hz else np.nan for p in points]
    k = int(np.nanargmin(first))
    diffs = [c.cnmp_difference_hz for p in points for c in p.channels if c.cnmp_difference_hz is not None]
    return CaseFindings(
        case=case,
        first_out_of_plane_hz=(float(first[0]), float(first[-1])),
        lowest_out_of_plane_hz=float(first[k]),
        lowest_at_stroke=points[k].stroke,
        what_moves=points[k].first_out_of_plane_what[0] if points[k].first_out_of_plane_what else "",
        band_margin_hz=None if study.band_hz is None else float(first[k] - study.band_hz[1]),
        cnmp_agree=_agree(points, "planar_classes"),
        cnmp_agree_same_segments=_agree(points, "planar_same_segments_classes"),
        largest_cnmp_difference_hz=max(diffs) if diffs else None,
        largest_out_of_plane_residue=max(c.out_of_plane_residue for p in points for c in p.channels),
        perturbations={
            z.perturbation: _perturbation_findings(points, i)
            for i, z in enumerate(points[0].channels[0].perturbations)
        },
    )
