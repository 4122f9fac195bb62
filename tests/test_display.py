"""Notebook display (issue 13): LinearModel, Modes, ChannelZeros and
SweepResult render as HTML tables that carry the numbers."""

from __future__ import annotations

import re

import numpy as np
import pytest

import flexnet
from flexnet import analysis
from flexnet.studies.sweep import sweep
from flexnet.viz import display

from .conftest import SR4DOF


@pytest.fixture(scope="module")
def model():
    return flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05).linearize()


@pytest.fixture(scope="module")
def shell():
    """An IPython shell whose HTML formatter knows flexnet's tables, as in Jupyter."""
    interactiveshell = pytest.importorskip("IPython.core.interactiveshell")
    shell = interactiveshell.InteractiveShell.instance()
    from flexnet.viz import notebook

    notebook.register(shell)
    return shell


def _html(shell, obj) -> str:
    """What Jupyter shows for ``obj``: its text/html rendering."""
    data, _ = shell.display_formatter.format(obj)
    return data["text/html"]


def _cells(page: str) -> list[str]:
    return re.findall(r"<td>(.*?)</td>", page)


def test_modes_render_every_frequency_and_shape_component(model, shell):
    m = analysis.modes(model)
    page = _html(shell, m)
    cells = _cells(page)
    for k, f in enumerate(m.frequencies_hz):
        assert f"{f:.4f}" in cells
        for v in m.shapes_unit[:, k]:
            assert f"{v:+.4f}" in cells
    # Table 1 model values at dm23 = 5 %, Y1o = 5 %, quoted to 0.01 Hz (docs/paper-comparison.md, Table 1)
    shown = [float(row) for row in re.findall(r"<tr><td>\d+</td><td>([\d.]+)</td>", page)]
    assert shown == pytest.approx([18.17, 27.60, 153.16, 156.92], abs=0.006)
    assert "<th>1.x</th>" in page and "frequency [Hz]" in page


def test_channel_zeros_render_the_cmp_and_cnmp_pairs_and_d(model, shell):
    z = analysis.zeros(model, "P", "X1")
    page = _html(shell, z)
    # one CNMP quartet at ≈ ±1.3 ± 155.6j Hz (docs/paper-comparison.md, Fig. 5)
    rows = re.findall(r"<tr><td>(.*?)</td><td>(.*?)</td>", page)
    classes = {cls: zero for zero, cls in rows}
    assert classes["CNMP"].startswith("+1.29") and "155.6" in classes["CNMP"]
    assert classes["CMP"].startswith("-1.29") and "155.6" in classes["CMP"]
    assert f"{z.discriminant:.6g}" in page and "sign −" in page
    assert "360.0°" in page


def test_linear_model_html_carries_m_k_and_the_channels(model):
    page = display.linear_model_html(model)
    cells = _cells(page)
    for matrix in (model.M, model.K):
        for v in display.without_roundoff(matrix).ravel():
            assert ("0" if v == 0 else f"{v:.6g}") in cells
    assert "M [kg]" in page and "K [N/m]" in page and "input P" in page and "output X1" in page
    assert "1.38778e-15" not in page  # K's roundoff entry is shown as 0


def test_sweep_result_html_carries_the_counts_and_axes():
    mech = flexnet.load(SR4DOF, dm23=0.05)
    result = sweep(mech, "P", "X1", grid={"Y1o": np.array([0.0, 0.05, 0.1])}, progress=False)
    page = display.sweep_result_html(result)
    assert "3 points" in page and "points with CNMP zeros: 1 (33.3 %)" in page
    assert _cells(page) == ["Y1o", "0", "0.1", "3"]


def test_linear_model_and_sweep_result_display_in_jupyter(model, shell):
    assert _html(shell, model) == display.linear_model_html(model)
    result = sweep(flexnet.load(SR4DOF), "P", "X1", grid={"Y1o": np.array([0.05])}, progress=False)
    assert _html(shell, result) == display.sweep_result_html(result)


def test_import_flexnet_inside_ipython_registers_the_tables(tmp_path):
    # a fresh interpreter running IPython, as a notebook kernel does: the first
    # `import flexnet` teaches the shell's formatter flexnet's tables
    import subprocess
    import sys

    pytest.importorskip("IPython")
    code = (
        "from IPython.core.interactiveshell import InteractiveShell\n"
        "shell = InteractiveShell.instance()\n"
        "import flexnet\n"
        f"model = flexnet.load({str(SR4DOF)!r}).linearize()\n"
        "data, _ = shell.display_formatter.format(model)\n"
        "print('text/html' in data and 'K [N/m]' in data['text/html'])\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert done.stdout.strip().endswith("True"), done.stderr
