"""Measured frequency responses: the CSV format of flexnet.format.frf (round
trips, units, comments, every refused file) and the measured-against-fitted
figure of flexnet.viz.identify_figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flexnet.errors import SchemaError
from flexnet.format.frf import MeasuredResponse, channel_unit, read_frf, write_frf
from flexnet.viz.figures import save
from flexnet.viz.identify_figures import FitCurve, fit_figure, relative_residual

F = np.array([10.0, 31.7, 100.0, 123.456789, 316.0, 1000.0])


def _response(f: np.ndarray, fn: float = 120.0, zeta: float = 0.02, k: float = 3e4) -> np.ndarray:
    """A single mode's compliance [m/N]: 1 / (k (1 − r² + 2jζr)), r = f / fn."""
    r = f / fn
    return 1.0 / (k * (1.0 - r**2 + 2j * zeta * r))


Z = _response(F)


def _csv(tmp_path: Path, text: str, name: str = "frf.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ------------------------------------------------------------------ round trips
@pytest.mark.parametrize("form", ["real_imag", "magnitude_phase"])
@pytest.mark.parametrize("unit, si", [("m/N", "m/N"), ("um/N", "m/N"), ("mrad/(N m)", "rad/(N m)")])
def test_write_then_read_round_trips(tmp_path, form, unit, si):
    path = write_frf(tmp_path / "x.csv", F, Z, unit=unit, form=form, comment="synthetic\nsecond line")
    read = read_frf(path)
    assert isinstance(read, MeasuredResponse)
    assert read.unit == si and read.file == str(path) and len(read) == len(F)
    np.testing.assert_array_equal(read.frequency_hz, F)  # repr of a float reads back exactly
    np.testing.assert_allclose(read.response, Z, rtol=1e-12, atol=0)
    assert not read.response.flags.writeable


def test_the_real_imag_form_in_si_round_trips_bit_for_bit(tmp_path):
    read = read_frf(write_frf(tmp_path / "x.csv", F, Z))
    np.testing.assert_array_equal(read.response, Z)


def test_micrometre_per_newton_converts_by_exactly_1e_minus_6(tmp_path):
    path = _csv(tmp_path, "frequency_hz,real [um/N],imag [um/N]\n10,1.5,-2\n20,3,0.25\n")
    read = read_frf(path)
    assert read.unit == "m/N"
    assert channel_unit("um/N") == (1e-6, "m/N")
    np.testing.assert_array_equal(read.response, np.array([1.5 - 2j, 3 + 0.25j]) * 1e-6)


def test_magnitude_phase_form_and_free_column_order(tmp_path):
    text = "phase_deg,coherence,magnitude [mm/N],frequency_hz\n90,0.99,2,1\n-180,0.5,0.5,2\n"
    read = read_frf(_csv(tmp_path, text))
    np.testing.assert_array_equal(read.frequency_hz, [1.0, 2.0])
    np.testing.assert_allclose(read.response, [2e-3j, -0.5e-3], rtol=0, atol=1e-18)


@pytest.mark.parametrize(
    "unit, factor, si",
    [
        ("rad/(N m)", 1.0, "rad/(N m)"),
        ("mrad/N", 1e-3, "rad/N"),
        ("mm/(N m)", 1e-3, "m/(N m)"),
        ("nm/N", 1e-9, "m/N"),
    ],
)
def test_every_kind_of_channel_unit(tmp_path, unit, factor, si):
    read = read_frf(_csv(tmp_path, f"frequency_hz,magnitude [{unit}],phase_deg [deg]\n1,1,0\n2,2,0\n"))
    assert read.unit == si
    np.testing.assert_allclose(read.response, [factor, 2 * factor], rtol=1e-15)


def test_comment_and_blank_lines_are_skipped_and_lines_still_counted(tmp_path):
    text = "# measured 2024-05-02\n\n  # shaker on stage 1\nfrequency_hz,real,imag\n1,1,0\n# mid-file note\n2,2,0\nx,3,0\n"
    path = _csv(tmp_path, text)
    with pytest.raises(SchemaError) as caught:
        read_frf(path)
    assert caught.value.describe().startswith(f"{path}:8: field `frequency_hz`:")
    read = read_frf(_csv(tmp_path, text.replace("x,3,0\n", ""), "ok.csv"))
    np.testing.assert_array_equal(read.response, [1.0, 2.0])


def test_a_bom_and_crlf_line_ends_are_read(tmp_path):
    path = tmp_path / "win.csv"
    path.write_bytes("\ufefffrequency_hz,real,imag\r\n1,1,0\r\n2,2,0\r\n".encode())
    np.testing.assert_array_equal(read_frf(path).frequency_hz, [1.0, 2.0])


# ------------------------------------------------------------------ refused files
HEADER = "frequency_hz,real,imag"
BAD = {
    "no frequency column": ("# c\nf_hz_x,real,imag\n1,1,0\n2,1,0\n", "frequency_hz", 2, "no `frequency_hz`"),
    "neither pair": ("frequency_hz,coherence\n1,1\n2,1\n", "", 1, "neither"),
    "both pairs": ("frequency_hz,real,imag,magnitude,phase_deg\n1,1,0,1,0\n2,1,0,1,0\n", "", 1, "both"),
    "half a pair": ("frequency_hz,real\n1,1\n2,1\n", "imag", 1, "no `imag`"),
    "units disagree": ("frequency_hz,real [um/N],imag [mm/N]\n1,1,0\n2,1,0\n", "imag", 1, "same unit"),
    "unit on one column only": ("frequency_hz,real [um/N],imag\n1,1,0\n2,1,0\n", "imag", 1, "states no unit"),
    "not a channel unit": ("frequency_hz,magnitude [kg],phase_deg\n1,1,0\n2,1,0\n", "magnitude", 1, "a mass"),
    "unparenthesized product": (
        "frequency_hz,real [rad/N m],imag [rad/N m]\n1,1,0\n2,1,0\n",
        "real",
        1,
        "rad/(N m)",
    ),
    "unknown unit": (
        "frequency_hz,real [blorbs/N],imag [blorbs/N]\n1,1,0\n2,1,0\n",
        "real",
        1,
        "unknown unit",
    ),
    "phase not in degrees": ("frequency_hz,magnitude,phase_deg [rad]\n1,1,0\n2,1,0\n", "phase_deg", 1, "deg"),
    "frequency in kHz": ("frequency_hz [kHz],real,imag\n1,1,0\n2,1,0\n", "frequency_hz", 1, "Hz"),
    "misspelt column": ("frequency_hz,magnitude,phase\n1,1,0\n2,1,0\n", "phase", 1, "phase_deg"),
    "magnitude in dB": ("frequency_hz,magnitude_db,phase_deg\n1,1,0\n2,1,0\n", "magnitude_db", 1, "linear"),
    "repeated column": ("frequency_hz,real,imag,real\n1,1,0,1\n2,1,0,1\n", "real", 1, "twice"),
    "non-numeric cell": (f"{HEADER}\n1,1,0\n2,abc,0\n", "real", 3, "`abc` is not a number"),
    "empty cell": (f"{HEADER}\n1,1,0\n2,1,\n", "imag", 3, "empty cell"),
    "nan": (f"{HEADER}\n1,1,0\n2,nan,0\n", "real", 3, "not a finite"),
    "inf": (f"{HEADER}\n1,1,0\n2,1,-inf\n", "imag", 3, "not a finite"),
    "zero frequency": (f"{HEADER}\n0,1,0\n2,1,0\n", "frequency_hz", 2, "not positive"),
    "negative frequency": (f"{HEADER}\n-1,1,0\n2,1,0\n", "frequency_hz", 2, "not positive"),
    "repeated frequency": (f"{HEADER}\n1,1,0\n2,1,0\n2,1,0\n", "frequency_hz", 4, "strictly increasing"),
    "decreasing frequency": (f"# c\n{HEADER}\n2,1,0\n1,1,0\n", "frequency_hz", 4, "line 3"),
    "one row": (f"{HEADER}\n1,1,0\n", "frequency_hz", 1, "at least 2"),
    "no rows": (f"{HEADER}\n", "frequency_hz", 1, "at least 2"),
    "short row": (f"{HEADER}\n1,1,0\n2,1\n", "", 3, "2 cells"),
    "negative magnitude": ("frequency_hz,magnitude,phase_deg\n1,1,0\n2,-1,0\n", "magnitude", 3, "negative"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_file_names_the_file_the_line_and_the_column(tmp_path, case):
    text, column, line, says = BAD[case]
    path = _csv(tmp_path, text)
    with pytest.raises(SchemaError) as caught:
        read_frf(path)
    error = caught.value
    (problem,) = error.problems
    assert error.file == str(path)
    assert (problem.path, problem.line) == (column, line), problem
    message = error.describe()
    field = f" field `{column}`:" if column else ""
    assert message.startswith(f"{path}:{line}:{field} "), message
    assert says in message


@pytest.mark.parametrize(
    "content, says",
    [(None, "cannot read"), ("", "empty"), ("  \n\n", "empty"), ("# only\n# comments\n", "comments")],
)
def test_a_missing_empty_or_headerless_file_is_refused(tmp_path, content, says):
    path = tmp_path / "frf.csv"
    if content is not None:
        path.write_text(content)
    with pytest.raises(SchemaError) as caught:
        read_frf(path)
    assert caught.value.describe().startswith(f"{path}: ") and says in str(caught.value)


def test_a_file_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "frf.csv"
    path.write_bytes(b"frequency_hz,real,imag\n1,\xff,0\n")
    with pytest.raises(SchemaError, match="not UTF-8"):
        read_frf(path)


def test_unknown_columns_are_ignored_even_when_not_numbers(tmp_path):
    text = "frequency_hz,note,real,imag,temperature [K]\n1,start,1,0,293\n2,,2,0,n/a\n"
    np.testing.assert_array_equal(read_frf(_csv(tmp_path, text)).response, [1.0, 2.0])


def test_write_refuses_what_read_would_refuse(tmp_path):
    with pytest.raises(ValueError, match="strictly increasing"):
        write_frf(tmp_path / "x.csv", [2.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="same length"):
        write_frf(tmp_path / "x.csv", [1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="form"):
        write_frf(tmp_path / "x.csv", [1.0, 2.0], [1.0, 1.0], form="polar")
    with pytest.raises(ValueError, match="mass"):
        write_frf(tmp_path / "x.csv", [1.0, 2.0], [1.0, 1.0], unit="kg")


# ------------------------------------------------------------------ the figure
def _curves() -> list[FitCurve]:
    f = np.geomspace(20.0, 500.0, 40)
    return [
        FitCurve("Ymso = 0 mm", f, _response(f), _response(f, fn=121.0)),
        FitCurve("Ymso = 1.5 mm", f, _response(f, fn=150.0), _response(f, fn=150.0, zeta=0.03)),
    ]


def test_the_fit_figure_has_three_panels_on_a_log_frequency_axis(tmp_path):
    curves = _curves()
    fig = fit_figure(curves, title="sr4dof, 1.x → 3.x")
    axes = fig.get_axes()
    assert len(axes) == 3
    assert all(ax.get_xscale() == "log" for ax in axes)
    assert axes[0].get_title() == "sr4dof, 1.x → 3.x"
    assert "dB re 1 m/N" in axes[0].get_ylabel() and "deg" in axes[1].get_ylabel()
    assert axes[2].get_xlabel() == "frequency [Hz]"
    # markers (measured) and a line (fitted) per curve, one colour per curve
    mag = axes[0].get_lines()
    assert [line.get_linestyle() for line in mag] == ["None", "-", "None", "-"]
    assert mag[0].get_color() == mag[1].get_color() != mag[2].get_color()
    np.testing.assert_allclose(mag[1].get_ydata(), 20 * np.log10(np.abs(curves[0].fitted)))
    save(fig, tmp_path / "fit.png")
    assert (tmp_path / "fit.png").stat().st_size > 1000


def test_the_residual_panel_plots_the_relative_residual():
    curves = _curves()
    lines = fit_figure(curves).get_axes()[2].get_lines()
    assert len(lines) == len(curves)
    for line, curve in zip(lines, curves):
        expected = np.abs(curve.measured - curve.fitted) / np.abs(curve.measured)
        assert expected.max() > 1e-3  # the fits differ: the check below is not 0 == 0
        np.testing.assert_array_equal(line.get_xdata(), curve.frequency_hz)
        np.testing.assert_allclose(line.get_ydata(), expected, rtol=1e-14)
    assert np.isnan(relative_residual(np.array([0.0]), np.array([1.0]))[0])


def test_the_phase_panel_puts_the_fit_on_the_measured_branch():
    f = np.array([1.0, 2.0, 3.0])
    measured = np.exp(1j * np.radians([-179.0, -179.5, -179.9]))
    fitted = np.exp(1j * np.radians([179.0, 179.5, 179.9]))  # 2° away, but across the ±180° cut
    lines = fit_figure([FitCurve("x", f, measured, fitted)]).get_axes()[1].get_lines()
    assert np.max(np.abs(lines[1].get_ydata() - lines[0].get_ydata())) < 3.0


def test_curves_of_different_units_are_labelled_each_and_shapes_are_checked():
    f = np.array([1.0, 2.0])
    fig = fit_figure([FitCurve("a", f, [1, 2], [1, 2]), FitCurve("b", f, [1, 2], [1, 2], unit="rad/(N m)")])
    labels = fig.get_axes()[0].get_legend().get_texts()
    assert [t.get_text() for t in labels][:2] == ["a [m/N]", "b [rad/(N m)]"]
    with pytest.raises(ValueError):
        FitCurve("bad", f, [1, 2, 3], [1, 2])
    with pytest.raises(ValueError):
        fit_figure([])
