"""Analysis of a linear model: modes, frequency response, zeros and their classes, D, transmission zeros, limits.

One module per job: :mod:`~flexnet.analysis.modal` (natural frequencies and
mode shapes), :mod:`~flexnet.analysis.pencil` (the structured zero pencil),
:mod:`~flexnet.analysis.classes` (zero classes and the discriminant D of
eq. (8)), :mod:`~flexnet.analysis.channel_zeros` (the zeros of a channel),
:mod:`~flexnet.analysis.response` (frequency response and phase drop),
:mod:`~flexnet.analysis.transmission` (MIMO transmission zeros),
:mod:`~flexnet.analysis.limits` (the Freudenberg-Looze bound) and
:mod:`~flexnet.analysis.cnmp_physics` (modal residues and the modes behind a
quartet).  The names below are the ones most used.
"""

from flexnet.analysis.channel_zeros import (
    BAND_FACTOR,
    CANCELLATION_TOLERANCE,
    ChannelZeros,
    damped_zeros,
    modal_zeros_batch,
    relative_degree_batch,
    split_band,
    zeros,
)
from flexnet.analysis.classes import (
    ORIGIN_TOLERANCE,
    REAL_TOLERANCE,
    ZERO_CLASSES,
    ZERO_LABELS,
    class_counts,
    classify_batch,
    classify_u,
    cubic_discriminant,
    discriminant,
    discriminant_batch,
)
from flexnet.analysis.modal import Modes, modes, residues
from flexnet.analysis.pencil import pencil_zeros
from flexnet.analysis.response import FrequencyResponse, frequency_response, measured_phase_drop

__all__ = [
    "BAND_FACTOR",
    "CANCELLATION_TOLERANCE",
    "ChannelZeros",
    "damped_zeros",
    "modal_zeros_batch",
    "relative_degree_batch",
    "split_band",
    "zeros",
    "FrequencyResponse",
    "frequency_response",
    "measured_phase_drop",
    "Modes",
    "modes",
    "residues",
    "ORIGIN_TOLERANCE",
    "REAL_TOLERANCE",
    "ZERO_CLASSES",
    "ZERO_LABELS",
    "class_counts",
    "classify_batch",
    "classify_u",
    "cubic_discriminant",
    "discriminant",
    "discriminant_batch",
    "pencil_zeros",
]
