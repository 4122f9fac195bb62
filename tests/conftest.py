"""Shared fixtures: paths of the shipped mechanisms and a CLI runner."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MECHANISMS = ROOT / "mechanisms"
SR4DOF = MECHANISMS / "sr4dof.yaml"
XY_STAGE = MECHANISMS / "xy_stage.yaml"


@pytest.fixture
def run_cli(capsys):
    """Run the CLI in-process; returns (exit status, stdout, stderr)."""
    from flexnet.cli.app import main

    def run(*argv: str):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse errors
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run


@pytest.fixture
def run_json(run_cli):
    """Run a CLI command with --json and parse its output."""

    def run(*argv: str):
        code, out, err = run_cli(*argv, "--json")
        assert code == 0, err
        return json.loads(out)

    return run
