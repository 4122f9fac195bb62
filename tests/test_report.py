"""Reports: `flexnet reproduce` and `flexnet report` (issue 5)."""

from __future__ import annotations

import json

import pytest

from .conftest import SR4DOF, XY_STAGE

REPRODUCE_SECTIONS = [
    "dof",
    "table1",
    "fig4",
    "fig5",
    "fig6",
    "fig7",
    "table2",
    "beam_mass",
    "rotating_beams",
    "control",
]


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    from flexnet.cli import main

    out = tmp_path_factory.mktemp("reproduce")
    assert main(["--quiet", "reproduce", "--out", str(out)]) == 0
    return out


def test_reproduce_writes_every_result(reproduced):
    page = (reproduced / "report.html").read_text(encoding="utf-8")
    results = json.loads((reproduced / "results.json").read_text(encoding="utf-8"))
    assert list(results) == REPRODUCE_SECTIONS
    for key in REPRODUCE_SECTIONS:
        assert f"id='{key}'" in page
    # figures are embedded, so the page is self-contained: Fig. 4, 5, 6 and three veering plots at least
    assert page.count("data:image/png;base64,") >= 6


def test_reproduce_results_carry_the_papers_claims(reproduced):
    results = json.loads((reproduced / "results.json").read_text(encoding="utf-8"))
    assert results["dof"]["sr4dof"]["dof"] == 4 and results["dof"]["xy_stage"]["dof"] == 10
    cases = {(c["Y1o"], c["dm23"]): c for c in results["fig5"]["cases"]}
    # Fig. 5 / Sec. 4.1: 360° extra phase drop only for Y1o = 5 %, dm23 = 5 %
    assert cases[(0.05, 0.05)]["phase_drop_deg"] == 360.0
    assert all(c["phase_drop_deg"] == 0.0 for k, c in cases.items() if k != (0.05, 0.05))
    # Fig. 6 / Sec. 4.2: no CNMP zeros for m2 <= m3
    dm23 = results["fig6"]["axes"]["dm23"]
    cnmp = results["fig6"]["cnmp"]
    assert all(cnmp[i][j] == 0 for i in range(len(cnmp)) for j, d in enumerate(dm23) if d <= 0)
    assert any(cnmp[i][j] > 0 for i in range(len(cnmp)) for j, d in enumerate(dm23) if d > 0)
    # Table 2: predicted (zeros) and measured (response) phase drops agree in every row
    for row in results["table2"]["rows"]:
        assert row["predicted_deg"] == pytest.approx(row["measured_deg"], abs=1.0)


def test_report_for_any_mechanism_contains_every_section(run_cli, tmp_path):
    code, out, err = run_cli(
        "--quiet",
        "report",
        SR4DOF,
        "--input",
        "P",
        "--output",
        "X1",
        "--set",
        "dm23=0.05",
        "--grid",
        "Y1o=0:0.1:11",
        "--grid",
        "dm23=-0.05:0.05:5",
        "--out",
        tmp_path,
    )
    assert code == 0, err
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    for key in ("dof", "operating_point", "modes", "zeros", "cnmp_map"):
        assert f"id='{key}'" in page
    results = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    assert (
        results["zeros"]["classes"]["CNMP"] == 2
    )  # Y1o = 5 %, dm23 = 5 %: one quartet (docs/paper-comparison.md, Reference values)
    assert len(results["cnmp_map"]["cnmp"]) == 11


def test_report_rejects_a_bad_grid(run_cli, tmp_path):
    code, _, err = run_cli(
        "report", XY_STAGE, "--input", "Fx", "--output", "Xms", "--grid", "Ymso=0:0.1", "--out", tmp_path
    )
    assert code == 2
    assert "--grid" in err and "Traceback" not in err


def _report(run_cli, *extra):
    return run_cli(
        "--quiet", "report", SR4DOF, "--input", "P", "--output", "X1", "--grid", "Y1o=0.04:0.06:2", *extra
    )


def test_report_names_its_default_folder_after_the_mechanism(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = _report(run_cli)
    assert code == 0, err
    page = (tmp_path / "flexnet-report-sr4dof" / "report.html").read_text(encoding="utf-8")
    assert "<meta name='flexnet-report' content='the report of sr4dof'>" in page
    assert not (tmp_path / "flexnet-report").exists()  # reproduce's folder is left alone
    # the same report is updated in place without --force
    assert _report(run_cli)[0] == 0


def test_no_report_overwrites_another_without_force(run_cli, tmp_path):
    out = tmp_path / "out"
    assert _report(run_cli, "--out", out)[0] == 0
    before = (out / "report.html").read_text(encoding="utf-8")
    code, _, err = run_cli("--quiet", "reproduce", "--out", out)
    assert code == 2
    assert "holds the report of sr4dof" in err and "--force" in err and "Traceback" not in err
    assert (out / "report.html").read_text(encoding="utf-8") == before
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "report.html").write_text("<html>my own page</html>")
    code, _, err = _report(run_cli, "--out", tmp_path / "mine")
    assert code == 2 and "a report.html flexnet did not write" in err
    assert _report(run_cli, "--out", tmp_path / "mine", "--force")[0] == 0
    assert "flexnet report" in (tmp_path / "mine" / "report.html").read_text(encoding="utf-8")
