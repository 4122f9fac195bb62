"""Packaging (issue 13): the shipped mechanisms and starters are package data,
addressable by name, and the wheel carries them."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile

import pytest

import flexnet
from flexnet.errors import SchemaError
from flexnet.format.library import names, resolve, starter_names

from .conftest import MECHANISMS, ROOT, SR4DOF


def test_the_shipped_names_are_the_files_of_the_mechanisms_folder():
    assert names() == sorted(p.stem for p in MECHANISMS.glob("*.yaml"))
    assert set(starter_names()) == {"parallelogram", "dpfm", "sr4dof"}


def test_a_name_resolves_to_the_one_copy_of_the_file():
    assert resolve("sr4dof").read_bytes() == SR4DOF.read_bytes()


def test_a_name_loads_from_any_folder(tmp_path, monkeypatch, run_cli):
    monkeypatch.chdir(tmp_path)
    assert flexnet.load("sr4dof").dof == 4
    code, out, err = run_cli("info", "xy_stage")
    assert code == 0, err
    assert "DOF: 10" in out


def test_an_existing_path_wins_over_a_shipped_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sr4dof").write_text((MECHANISMS / "dpfm.yaml").read_text())
    assert flexnet.load("sr4dof").name == "dpfm"


def test_an_unknown_name_lists_the_shipped_ones(tmp_path, monkeypatch, run_cli):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(
        SchemaError,
        match="shipped: cross_pivot, dpfm, leaf_guide, leaf_guide_3d, lever_amplifier, sr4dof, sr4dof_3d, sr4dof_beams, xy_stage, xy_stage_3d, xy_stage_beams",
    ):
        flexnet.load("sr5dof")
    code, _, err = run_cli("info", "sr5dof")
    assert code == 2
    assert err.startswith("flexnet: error: sr5dof:") and "Traceback" not in err
    # a missing path is reported as a missing file, not looked up as a name
    code, _, err = run_cli("info", "nothere/sr4dof.yaml")
    assert code == 2 and "cannot read the file" in err


def test_check_accepts_a_name(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli("check", "sr4dof")
    assert code == 0, err
    assert "4 DOF" in out


def test_the_wheel_carries_the_mechanisms_and_starters(tmp_path):
    # pip builds in an isolated environment, as for a user's `pip install .`, from a
    # copy of the sources without earlier build products (a stale build/ folder
    # would hide a package missing from the package list)
    source = tmp_path / "source"
    shutil.copytree(
        ROOT,
        source,
        ignore=shutil.ignore_patterns(".git", "build", "dist", "*.egg-info", "__pycache__", "site"),
    )
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "-w",
            tmp_path,
            source,
        ],
        capture_output=True,
        text=True,
        timeout=600,  # a guard against a hang, not a speed check
    )
    assert done.returncode == 0, done.stderr
    (wheel,) = tmp_path.glob("flexnet-*.whl")
    listed = set(zipfile.ZipFile(wheel).namelist())
    for name in names():
        assert f"flexnet/mechanisms/{name}.yaml" in listed
    for kind in starter_names():
        assert f"flexnet/starters/{kind}.yaml" in listed
    assert "flexnet/cli/structure.py" in listed and "flexnet/format/library.py" in listed
    # every module of the source tree, subpackages included, and the cached FE map
    for module in (ROOT / "flexnet").rglob("*.py"):
        assert module.relative_to(ROOT).as_posix() in listed, module
    assert "flexnet/paper/cached/fe_cnmp_sr4dof.json" in listed
