"""Does CNMP onset coincide with curve veering?  A reproducible study over
random mechanisms and random operating paths (docs/cnmp-physics.md).

A **path** moves a mechanism (a random one from
:func:`flexnet.checks.random_mechanisms.random_path`, or a shipped one) along one
parameter t ∈ [0, 1]: its prescribed displacements grow from 0.2 A to A
times the generated ones (A ~ U(1, 2.5); starting off zero, where the X and
Y motions decouple and modes cancel) and one stage's mass changes by a
factor 1 + t·B (B ~ U(-0.5, 1)).  Along it, for one declared channel:

* **CNMP transitions** are the t where the number of CNMP quartets changes,
  bracketed on the path grid and refined by bisection on the zero classes
  of :func:`flexnet.analysis.zeros` (to ``T_TOLERANCE``); an onset's
  generating mode pair comes from :func:`flexnet.analysis.cnmp_physics.quartets` on
  its CNMP side;
* **veerings** are interior local minima of the gap between adjacent sorted
  modes (i, i+1), refined by a parabola through the three grid values,
  across which the two modes exchange shape — between the bracketing local
  maxima of the gap (or the path ends), MAC(φᵢ(left), φᵢ₊₁(right)) >
  MAC(φᵢ(left), φᵢ(right)) (the modal assurance criterion,
  :func:`flexnet.studies.mac`) — and where the gap falls to at most ``DIP``
  of its smaller bracketing value (a pronounced minimum, not a drift).

A transition **coincides** with a veering when a veering of its generating
pair lies within ``NEAR`` (in t) of it; the study counts coincidences,
distances and the counter-examples both ways.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from flexnet.analysis.channel_zeros import zeros
from flexnet.analysis.cnmp_physics import quartets
from flexnet.errors import FlexnetError
from flexnet.model.mechanism import Mechanism
from flexnet.studies.mode_tracking import mac
from flexnet.studies.sweep import sweep

__all__ = [
    "Veer",
    "Transition",
    "PathTrial",
    "StudySummary",
    "find_veerings",
    "refine_transition",
    "trial_along",
    "run_study",
    "shipped_path",
    "FAMILIES",
    "summarize",
    "T_TOLERANCE",
    "NEAR",
    "DIP",
]

#: Bisection tolerance of a CNMP transition in the path parameter t [-].
T_TOLERANCE = 1e-4
#: Largest |t_transition − t_veering| called a coincidence (5 % of the path).
NEAR = 0.05
#: A veering's gap minimum is at most this fraction of the gaps at its bracketing maxima.
DIP = 0.8


@dataclass
class Veer:
    """A veering of sorted modes ``pair`` (1-based) at path parameter ``t``."""

    t: float
    pair: tuple[int, int]
    gap_hz: float
    frequency_hz: float


@dataclass
class Transition:
    """A change of the number of CNMP quartets at ``t``; ``onset`` when it grows
    with t; ``pair`` the generating mode pair on its CNMP side (1-based; a
    None side for a quartet outside the modal band)."""

    t: float
    onset: bool
    pair: tuple[int | None, int | None]
    zero_hz: complex


@dataclass
class PathTrial:
    """One random mechanism, channel and path, and what happens along it."""

    seed: int
    channel: tuple[str, str]
    t: np.ndarray
    frequencies_hz: np.ndarray
    cnmp: np.ndarray
    veerings: list[Veer]
    transitions: list[Transition]
    notes: list[str] = field(default_factory=list)


def _brackets(gap: np.ndarray, k: int) -> tuple[int, int]:
    """The local maxima of ``gap`` around the minimum at ``k`` (or the path ends)."""
    lo = k
    while lo > 0 and gap[lo - 1] >= gap[lo]:
        lo -= 1
    hi = k
    while hi < gap.size - 1 and gap[hi + 1] >= gap[hi]:
        hi += 1
    return lo, hi


def find_veerings(t: np.ndarray, frequencies_hz: np.ndarray, shapes: np.ndarray) -> list[Veer]:
    """Veerings along a path (module docstring) from sorted frequencies [Hz]
    (points × n) and unit shapes (points × n × n, columns by sorted mode).

    A minimum of the gap of sorted modes i, i+1 is a veering when the gap
    there is at most DIP times the smaller of the gaps at the bracketing
    local maxima (or path ends), and the two modes exchange shape between
    those brackets: MAC(φᵢ(left), φᵢ₊₁(right)) > MAC(φᵢ(left), φᵢ(right)).
    """
    found = []
    for i in range(frequencies_hz.shape[1] - 1):
        gap = frequencies_hz[:, i + 1] - frequencies_hz[:, i]
        for k in range(1, t.size - 1):
            if not (gap[k] < gap[k - 1] and gap[k] <= gap[k + 1]):
                continue
            lo, hi = _brackets(gap, k)
            if gap[k] > DIP * min(gap[lo], gap[hi]):
                continue
            same = mac(shapes[lo][:, [i]], shapes[hi][:, [i]])[0, 0]
            swapped = mac(shapes[lo][:, [i]], shapes[hi][:, [i + 1]])[0, 0]
            if swapped <= same:
                continue
            tk, gk = _parabola_minimum(t[k - 1 : k + 2], gap[k - 1 : k + 2])
            found.append(Veer(tk, (i + 1, i + 2), gk, float(frequencies_hz[k, i : i + 2].mean())))
    return sorted(found, key=lambda v: v.t)


def _parabola_minimum(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Vertex of the parabola through three points (the middle one lowest)."""
    (x0, x1, x2), (y0, y1, y2) = x, y
    denominator = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denominator
    b = (x2**2 * (y0 - y1) + x1**2 * (y2 - y0) + x0**2 * (y1 - y2)) / denominator
    if a <= 0:
        return float(x1), float(y1)
    vertex = float(np.clip(-b / (2 * a), x0, x2))
    return vertex, float(y1 - a * (x1 - vertex) ** 2)


def _at(mech: Mechanism, ends: dict, t: float) -> Mechanism:
    return mech.with_parameters(**{k: v(t) if callable(v) else v * t for k, v in ends.items()})


def _quartets_at(mech: Mechanism, channel, ends: dict, t: float) -> int:
    return zeros(_at(mech, ends, t).linearize(), *channel).classes["CNMP"] // 2


def refine_transition(mech: Mechanism, channel, ends: dict, t0: float, t1: float, n0: int) -> Transition:
    """Bisect the change of the quartet count between path values t0 < t1 (count
    ``n0`` at t0) to T_TOLERANCE; the pair is read on the side with more quartets.
    ``ends`` maps each path parameter to its value at t = 1 (linear from 0) or
    to a function of t."""
    lo, hi = t0, t1
    while hi - lo > T_TOLERANCE:
        mid = 0.5 * (lo + hi)
        if _quartets_at(mech, channel, ends, mid) == n0:
            lo = mid
        else:
            hi = mid
    n1 = _quartets_at(mech, channel, ends, hi)
    model = _at(mech, ends, hi if n1 > n0 else lo).linearize()
    found = quartets(model, zeros(model, *channel))
    pair, zero = (found[0].modes, found[0].zero_hz) if found else ((None, None), complex("nan"))
    return Transition(0.5 * (lo + hi), n1 > n0, pair, zero)


def trial_along(mech: Mechanism, channel, ends: dict, points: int = 61, seed: int = -1) -> PathTrial | None:
    """Frequencies, quartets, veerings and transitions along a path t ∈ [0, 1]
    (``ends`` as in :func:`refine_transition`); None where a point has no
    zeros or an unclassifiable one."""
    t = np.linspace(0.0, 1.0, points)
    samples = {k: v(t) if callable(v) else v * t for k, v in ends.items()}
    try:
        result = sweep(mech, *channel, samples=samples, shapes=True, progress=False)
    except FlexnetError:
        return None
    if result.data["zero_channel"].any() or result.data["indeterminate"].any():
        return None
    freq, shapes, cnmp = result.data["frequencies_hz"], result.data["shapes"], result.data["cnmp"] // 2
    transitions = [
        refine_transition(mech, channel, ends, t[k], t[k + 1], int(cnmp[k]))
        for k in np.flatnonzero(np.diff(cnmp))
    ]
    return PathTrial(
        seed=seed,
        channel=tuple(channel),
        t=t,
        frequencies_hz=freq,
        cnmp=cnmp,
        veerings=find_veerings(t, freq, shapes),
        transitions=transitions,
    )


#: Path families of shipped mechanisms: the SR4DOF and the XY stage with random
#: masses (the file name under the mechanisms directory, the channel, the
#: operating-point parameter and its range).  Random mechanisms are a family
#: too: pass :func:`flexnet.checks.random_mechanisms.random_path` to :func:`run_study`.
FAMILIES = {
    "sr4dof": ("sr4dof.yaml", ("P", "X1"), "Y1o", (0.005, 0.12)),
    "xy_stage": ("xy_stage.yaml", ("Fx", "Xms"), "Ymso", (0.005, 0.1)),
}


def shipped_path(family: str, seed: int, directory) -> tuple[Mechanism, tuple[str, str], dict]:
    """A shipped mechanism with random masses and its operating path: SR4DOF with
    dm23 ~ U(-0.1, 0.1) and m_secondary within ±10 %; the XY stage with its
    eight secondary masses deviating by N(0, 5 %)."""
    from flexnet.model.mechanism import load

    name, channel, parameter, (start, stop) = FAMILIES[family]
    rng = np.random.default_rng(seed)
    if family == "sr4dof":
        values = {"dm23": rng.uniform(-0.1, 0.1), "m_secondary": 0.018 * rng.uniform(0.9, 1.1)}
    else:
        values = {f"dm{c}": rng.normal(0.0, 0.05) for c in "abcdefgh"}
    mech = load(f"{directory}/{name}", **{k: float(v) for k, v in values.items()})
    return mech, channel, {parameter: lambda t: start + (stop - start) * t}


def run_study(
    trials: int,
    seed: int = 2017,
    points: int = 61,
    family: str | Callable[[int], tuple[Mechanism, tuple[str, str], dict]] = "sr4dof",
    directory: str = "mechanisms",
) -> list[PathTrial]:
    """``trials`` paths with seeds ``seed``, ``seed`` + 1, … (unusable draws
    skipped, not replaced).

    ``family`` is the name of a shipped family of :data:`FAMILIES` (whose files
    ``directory`` holds), or a function of the seed giving a path's mechanism,
    channel and end values, such as
    :func:`flexnet.checks.random_mechanisms.random_path`.
    """
    paths = family if callable(family) else (lambda s: shipped_path(family, s, directory))
    out = []
    for k in range(trials):
        try:
            trial = trial_along(*paths(seed + k), points, seed + k)
        except FlexnetError:
            trial = None
        if trial is not None:
            out.append(trial)
    return out


@dataclass
class StudySummary:
    """Counts of :func:`summarize` (see docs/cnmp-physics.md)."""

    paths: int
    paths_with_cnmp: int
    paths_with_veering: int
    onsets: int
    onsets_in_band: int  # the generating pair is two modes (not an outer range)
    coincident: int  # in-band onsets with a veering of their pair within NEAR
    distances: np.ndarray  # in-band onsets: |t_onset − t| of the nearest veering of the pair (NaN: none)
    intervals_in_band: int  # CNMP intervals (onset to the next transition or the path end)
    intervals_containing_veering: int  # ... holding a veering of their pair
    onset_without_veering: list[tuple[int, float, tuple]]  # (seed, t, pair): the pair never veers on the path
    veerings: int
    veerings_near_onset: int  # a CNMP onset of the channel within NEAR
    veerings_in_cnmp: int  # inside a CNMP interval of the channel
    veering_without_cnmp: list[
        tuple[int, float, tuple[int, int]]
    ]  # (seed, t, pair) on a path with no CNMP at all


def _intervals(trial: PathTrial) -> list[tuple[float, float, tuple]]:
    """(t_on, t_off, pair) of each in-band CNMP interval (offset: the next transition or 1)."""
    out = []
    for k, tr in enumerate(trial.transitions):
        if tr.onset and None not in tr.pair:
            end = trial.transitions[k + 1].t if k + 1 < len(trial.transitions) else 1.0
            out.append((tr.t, end, tr.pair))
    return out


def summarize(trials: list[PathTrial], near: float = NEAR) -> StudySummary:
    """Coincidences and counter-examples of CNMP onsets and veerings."""
    distances, lonely, quiet = [], [], []
    onsets = coincident = intervals = containing = veer_count = veer_near = veer_inside = 0
    for trial in trials:
        for tr in trial.transitions:
            if not tr.onset:
                continue
            onsets += 1
            if None in tr.pair:
                continue
            same = [v.t for v in trial.veerings if v.pair == tr.pair]
            d = min((abs(tr.t - tv) for tv in same), default=np.nan)
            distances.append(d)
            coincident += bool(d <= near)
            if not same:
                lonely.append((trial.seed, tr.t, tr.pair))
        spans = _intervals(trial)
        intervals += len(spans)
        containing += sum(any(v.pair == p and a <= v.t <= b for v in trial.veerings) for a, b, p in spans)
        for v in trial.veerings:
            veer_count += 1
            veer_near += any(tr.onset and abs(v.t - tr.t) <= near for tr in trial.transitions)
            veer_inside += any(a <= v.t <= b for a, b, _ in spans)
            if not trial.cnmp.any():
                quiet.append((trial.seed, v.t, v.pair))
    return StudySummary(
        paths=len(trials),
        paths_with_cnmp=sum(bool(t.cnmp.any()) for t in trials),
        paths_with_veering=sum(bool(t.veerings) for t in trials),
        onsets=onsets,
        onsets_in_band=len(distances),
        coincident=coincident,
        distances=np.array(distances, float),
        intervals_in_band=intervals,
        intervals_containing_veering=containing,
        onset_without_veering=lonely,
        veerings=veer_count,
        veerings_near_onset=veer_near,
        veerings_in_cnmp=veer_inside,
        veering_without_cnmp=quiet,
    )
