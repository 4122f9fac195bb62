"""Long sweeps lose nothing (issue 13): an interrupted sweep leaves a readable
partial result, ``resume`` finishes it, and the finished result is identical
to an uninterrupted run, array for array and dtype for dtype; the same for a
Dask run that loses a worker.  Every comparison is exact: a point's numbers
do not depend on which chunk computed it (tests/test_sweep.py checks chunking
bit for bit)."""

from __future__ import annotations

import importlib.util
import os
import re
import signal
from types import SimpleNamespace

import numpy as np
import pytest

import flexnet
from flexnet.studies.sweep import SweepInterrupted, SweepResult, sweep

from .conftest import SR4DOF, XY_STAGE

needs_distributed = pytest.mark.skipif(
    importlib.util.find_spec("distributed") is None,
    reason="dask.distributed is not installed (the optional `dask` extra)",
)

#: Y1o only moves the operating point (continuation path), dm23 only the masses.
GRID = {"Y1o": np.linspace(0.02, 0.09, 8), "dm23": np.linspace(-0.05, 0.05, 7)}
CHUNK = 10


@pytest.fixture(scope="module")
def sr4dof():
    return flexnet.load(SR4DOF)


@pytest.fixture(scope="module")
def uninterrupted(sr4dof):
    return sweep(sr4dof, "P", "X1", grid=GRID, chunk_size=CHUNK, limit=(2.0, 0.5), progress=False)


def _assert_identical(a: SweepResult, b: SweepResult) -> None:
    assert a.data.keys() == b.data.keys()
    for name in a.data:
        np.testing.assert_array_equal(a.data[name], b.data[name], err_msg=name, strict=True)


def _stop_after(chunks: int, calls: list | None = None):
    """A progress hook that interrupts after ``chunks`` chunks (recording the points done)."""
    calls = [] if calls is None else calls

    def hook(done: int, total: int) -> None:
        calls.append(done)
        if len(calls) == chunks:
            raise KeyboardInterrupt

    return hook


@pytest.mark.parametrize("suffix", [".nc", ".json", ".csv"])
def test_interrupt_leaves_a_partial_result_and_resume_finishes_it(sr4dof, uninterrupted, tmp_path, suffix):
    path = str(tmp_path / f"map{suffix}")
    options = dict(grid=GRID, chunk_size=CHUNK, limit=(2.0, 0.5), progress=False, checkpoint=path)
    calls = []
    with pytest.raises(SweepInterrupted) as stop:
        sweep(sr4dof, "P", "X1", on_chunk=_stop_after(3, calls), **options)
    assert (stop.value.saved, stop.value.done, stop.value.total) == (path, calls[-1], 56)
    assert 3 * CHUNK <= calls[-1] < 56  # chunks gather whole rows of 7 points up to at least 10
    partial = SweepResult.load(path)
    assert not partial.complete and int(partial.done.sum()) == calls[-1]
    done = partial.done
    for name in ("cnmp", "phase_drop_deg", "frequencies_hz", "band_limit_hz"):
        np.testing.assert_array_equal(partial.data[name][done], uninterrupted.data[name][done], err_msg=name)
    assert np.isnan(partial.data["phase_drop_deg"][~done]).all()  # not computed, and says so
    finished = sweep(sr4dof, "P", "X1", resume=True, **options)
    assert finished.complete
    _assert_identical(finished, uninterrupted)


def test_resume_after_a_second_interrupt(sr4dof, uninterrupted, tmp_path):
    path = str(tmp_path / "map.nc")
    options = dict(grid=GRID, chunk_size=CHUNK, limit=(2.0, 0.5), progress=False, checkpoint=path)
    first, second = [], []
    with pytest.raises(SweepInterrupted):
        sweep(sr4dof, "P", "X1", on_chunk=_stop_after(1, first), **options)
    with pytest.raises(SweepInterrupted) as stop:
        sweep(sr4dof, "P", "X1", resume=True, on_chunk=_stop_after(2, second), **options)
    assert stop.value.done == second[-1] > first[-1]
    _assert_identical(sweep(sr4dof, "P", "X1", resume=True, **options), uninterrupted)


def test_resume_of_random_xy_samples(tmp_path):
    xy = flexnet.load(XY_STAGE, Ymso=0.05)
    rng = np.random.default_rng(4)
    samples = {f"dm{c}": rng.normal(0.0, 0.05, 300) for c in "abcdefgh"}
    path = str(tmp_path / "xy.nc")
    options = dict(samples=samples, chunk_size=40, progress=False, checkpoint=path)
    with pytest.raises(SweepInterrupted):
        sweep(xy, "Fx", "Xms", on_chunk=_stop_after(4), **options)
    finished = sweep(xy, "Fx", "Xms", resume=True, **options)
    _assert_identical(finished, sweep(xy, "Fx", "Xms", samples=samples, chunk_size=40, progress=False))


def test_resume_refuses_another_sweeps_file(sr4dof, tmp_path):
    path = str(tmp_path / "map.json")
    with pytest.raises(SweepInterrupted):
        sweep(
            sr4dof,
            "P",
            "X1",
            grid=GRID,
            chunk_size=CHUNK,
            progress=False,
            checkpoint=path,
            on_chunk=_stop_after(1),
        )
    other = {"Y1o": GRID["Y1o"], "dm23": GRID["dm23"] + 0.01}
    with pytest.raises(flexnet.ModelError, match="different sweep"):
        sweep(sr4dof, "P", "X1", grid=other, progress=False, checkpoint=path, resume=True)
    with pytest.raises(
        flexnet.ModelError, match="different sweep"
    ):  # the same points, another parameter value
        sweep(
            sr4dof.with_parameters(m_secondary=0.02),
            "P",
            "X1",
            grid=GRID,
            progress=False,
            checkpoint=path,
            resume=True,
        )
    with pytest.raises(flexnet.ModelError, match="does not exist"):
        sweep(sr4dof, "P", "X1", grid=GRID, progress=False, checkpoint=str(tmp_path / "none.nc"), resume=True)


def test_periodic_checkpoints_are_written_while_the_sweep_runs(sr4dof, tmp_path):
    path = str(tmp_path / "map.nc")
    seen = []

    def hook(done, total):
        if os.path.exists(path):
            seen.append(int(SweepResult.load(path).done.sum()))

    sweep(
        sr4dof,
        "P",
        "X1",
        grid=GRID,
        chunk_size=CHUNK,
        progress=False,
        checkpoint=path,
        on_chunk=hook,
        checkpoint_every_s=0.0,
    )
    # one checkpoint per chunk, each with more points (none after the last chunk: the sweep is complete)
    assert len(set(seen)) >= 3 and seen == sorted(seen)


# ------------------------------------------------------------------- CLI
def test_cli_interrupted_sweep_exits_130_and_resume_finishes(run_cli, tmp_path, monkeypatch):
    from flexnet.studies.sweep import driver

    args = (
        "sweep",
        SR4DOF,
        "--input",
        "P",
        "--output",
        "X1",
        "--grid",
        "Y1o=0.02:0.09:30",
        "--grid",
        "dm23=-0.05:0.05:30",
    )
    full = tmp_path / "full.nc"
    assert run_cli(*args, "--out", full)[0] == 0
    monkeypatch.setattr(driver, "_chunk_size", lambda n: 100)
    real, calls = driver._chunk_task, []

    def interrupting(*task):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(*task)

    monkeypatch.setattr(driver, "_chunk_task", interrupting)
    out = tmp_path / "part.nc"
    code, _, err = run_cli(*args, "--out", out)
    stopped = re.search(r"interrupted after (\d+) of 900 points", err)
    assert code == 130 and stopped and "--resume" in err
    assert int(SweepResult.load(str(out)).done.sum()) == int(stopped.group(1)) > 0
    monkeypatch.setattr(driver, "_chunk_task", real)
    code, _, err = run_cli(*args, "--out", out, "--resume")
    assert code == 0, err
    _assert_identical(SweepResult.load(str(out)), SweepResult.load(str(full)))
    code, _, err = run_cli(*args, "--resume")
    assert code == 2 and "--resume needs --out" in err


# ------------------------------------------------------------------ Dask
@needs_distributed
def test_dask_sweep_that_loses_a_worker_equals_the_local_one(sr4dof, uninterrupted):
    """A worker is killed after the first chunk comes back; with no allowed
    failures the scheduler reports its running chunks as lost (KilledWorker)
    and the driver submits them again."""
    import dask
    from dask.distributed import Client, LocalCluster

    with (
        dask.config.set({"distributed.scheduler.allowed-failures": 0}),
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        victim = sorted(client.scheduler_info()["workers"])[0]
        pid = client.run(os.getpid, workers=[victim])[victim]
        killed = []

        def kill_one(done, total):
            if not killed:
                killed.append(pid)
                os.kill(pid, signal.SIGKILL)  # the nanny starts a new worker; its chunks are lost

        result = sweep(
            sr4dof,
            "P",
            "X1",
            grid=GRID,
            chunk_size=CHUNK,
            limit=(2.0, 0.5),
            progress=False,
            backend="dask",
            client=client,
            on_chunk=kill_one,
        )
    assert killed
    _assert_identical(result, uninterrupted)


@needs_distributed
def test_the_driver_submits_a_lost_chunk_again(sr4dof):
    """Whether the scheduler reschedules a killed worker's chunks itself or
    reports them lost depends on timing; here a chunk deterministically comes
    back as KilledWorker, and the driver must compute it again."""
    from dask.distributed import Client, LocalCluster
    from distributed.scheduler import KilledWorker

    from flexnet.studies.sweep import analyze_chunk, assemble_masses, driver
    from flexnet.studies.sweep.batched import _group

    group = _group(sr4dof, "P", "X1")
    M = assemble_masses(sr4dof, group, {"dm23": np.array([0.0, 0.05])}, 2)
    args = (group.K, M, group.Q, group.c, {"shapes": False, "limit": None})
    with (
        LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        runner = driver._Runner("dask", None, client)

        def lost():
            raise KilledWorker("chunk", SimpleNamespace(address="tcp://gone"), 0)

        pending = [(np.array([0, 1]), (client.submit(lost, pure=False), args))]
        ((idx, part),) = list(runner.gather(pending))
    assert runner.resubmitted == 1
    np.testing.assert_array_equal(part["cnmp"], analyze_chunk(*args[:4])["cnmp"])
    np.testing.assert_array_equal(part["frequencies_hz"], analyze_chunk(*args[:4])["frequencies_hz"])
