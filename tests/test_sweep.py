"""The sweep engine: batched results against the per-point analysis, reuse,
chunking, result files, the Dask backend and the memory bound.

Tolerances: batched and per-point analyses solve the same eigenproblems by
different LAPACK routes (batched Cholesky + eigh against scipy's generalized
eigh; a deflated pencil against scipy's QZ on the modal pencil), so
frequencies agree to roundoff (observed ~1e-14 relative) and are checked to
1e-9 relative; zero counts, phase drops and the sign of D are discrete and
must agree exactly.  Reuse, chunking and the Dask backend run the same
arithmetic on the same inputs and are compared bit for bit.
"""

from __future__ import annotations

import importlib.util
import json
import tracemalloc

import numpy as np
import pytest
import yaml

import flexnet
from flexnet.analysis import zeros
from flexnet.studies.sweep import (
    MEMORY_BUDGET_BYTES,
    SweepResult,
    analyze_chunk,
    assemble_masses,
    mass_only_parameters,
    sweep,
)
from flexnet.studies.sweep.batched import _chunk_size, _group, decoupled_blocks

from .conftest import MECHANISMS, SR4DOF, XY_STAGE

FREQUENCY_RTOL = 1e-9

#: Y1o × dm23 points that cover both sides of the CNMP region
#: (docs/paper-comparison.md: the band is Y1o = 4.15–9.70 % at dm23 = 5 %):
#: none for dm23 ≤ 0, one quartet at Y1o = 5 %, dm23 = 5 %.
SR4DOF_GRID = {"Y1o": [0.0, 0.02, 0.05, 0.08], "dm23": [-0.03, 0.0, 0.05]}
SECONDARY_MASSES = [f"dm{c}" for c in "abcdefgh"]


@pytest.fixture(scope="module")
def sr4dof():
    return flexnet.load(SR4DOF)


@pytest.fixture(scope="module")
def xy_stage():
    return flexnet.load(XY_STAGE, Ymso=0.05)


@pytest.fixture(scope="module")
def xy_samples():
    """30 random secondary-mass deviations, σ = 5 % (a tolerance study's draws)."""
    rng = np.random.default_rng(20170)
    return {name: rng.normal(0.0, 0.05, 30) for name in SECONDARY_MASSES}


@pytest.fixture(scope="module")
def sr4dof_map(sr4dof):
    return sweep(sr4dof, "P", "X1", grid=SR4DOF_GRID, progress=False)


def _assert_matches_point(data: dict, k, point) -> None:
    """The sweep's entry ``k`` agrees with the per-point ChannelZeros ``point``."""
    np.testing.assert_allclose(data["frequencies_hz"][k], point.frequencies_hz, rtol=FREQUENCY_RTOL)
    assert data["cnmp"][k] == point.classes["CNMP"]
    assert data["rnmp"][k] == point.classes["RNMP"]
    assert data["phase_drop_deg"][k] == point.phase_drop_deg


def _assert_identical(a: SweepResult, b: SweepResult) -> None:
    assert a.data.keys() == b.data.keys()
    for name in a.data:
        assert a.data[name].dtype == b.data[name].dtype, name
        np.testing.assert_array_equal(a.data[name], b.data[name], err_msg=name, strict=True)


# ------------------------------------------------ batched = per point
def test_sr4dof_grid_matches_per_point_analysis(sr4dof, sr4dof_map):
    for i, y1o in enumerate(SR4DOF_GRID["Y1o"]):
        for j, dm23 in enumerate(SR4DOF_GRID["dm23"]):
            point = zeros(sr4dof.with_parameters(Y1o=y1o, dm23=dm23).linearize(), "P", "X1")
            _assert_matches_point(sr4dof_map.data, (i, j), point)
            assert sr4dof_map.data["discriminant_reliable"][i, j] == point.discriminant_reliable
            assert np.sign(sr4dof_map.data["discriminant"][i, j]) == np.sign(point.discriminant)


def test_sr4dof_grid_finds_the_cnmp_quartet_only_for_positive_asymmetry(sr4dof_map):
    cnmp, disc = sr4dof_map.data["cnmp"], sr4dof_map.data["discriminant"]
    assert sr4dof_map.shape == (4, 3)
    assert cnmp[2, 2] == 2 and disc[2, 2] < 0  # Y1o = 5 %, dm23 = 5 %: one quartet, D < 0
    assert not cnmp[:, :2].any()  # dm23 ≤ 0: none
    np.testing.assert_array_equal(sr4dof_map.data["phase_drop_deg"], 180.0 * cnmp)


def test_xy_mass_samples_match_per_point_analysis(xy_stage, xy_samples):
    for output in ("Xms", "Yms"):
        result = sweep(xy_stage, "Fx", output, samples=xy_samples, progress=False)
        assert result.shape == (30,)
        for k in range(30):
            point_mech = xy_stage.with_parameters(**{n: v[k] for n, v in xy_samples.items()})
            _assert_matches_point(result.data, k, zeros(point_mech.linearize(), "Fx", output))
        assert np.isnan(result.data["discriminant"]).all()  # D is for 4-DOF channels only
        assert not result.data["discriminant_reliable"].any()
        np.testing.assert_array_equal(result.samples["dma"], xy_samples["dma"])


def test_xy_mass_samples_include_cnmp_and_clean_points(xy_stage, xy_samples):
    result = sweep(xy_stage, "Fx", "Xms", samples=xy_samples, progress=False)
    assert 0 < np.count_nonzero(result.data["cnmp"]) < 30


def test_mode_shapes_match_per_point_analysis(sr4dof):
    result = sweep(sr4dof, "P", "X1", grid={"dm23": [0.05]}, shapes=True, progress=False)
    model = sr4dof.with_parameters(dm23=0.05).linearize()
    shapes = result.data["shapes"][0]
    np.testing.assert_allclose(np.linalg.norm(shapes, axis=0), 1.0, rtol=1e-12)
    # M-orthogonality of the reported shapes (distinct frequencies at this point).
    gram = shapes.T @ model.M @ shapes
    off = gram - np.diag(np.diag(gram))
    assert np.abs(off).max() <= 1e-10 * np.abs(np.diag(gram)).max()
    # Each shape is an eigenvector: K φ = ω² M φ.
    w2 = (2 * np.pi * result.data["frequencies_hz"][0]) ** 2
    np.testing.assert_allclose(model.K @ shapes, model.M @ shapes * w2, rtol=1e-8, atol=1e-8 * w2.max())


# ------------------------------------------------------ parameter roles
def test_mass_only_parameters_of_sr4dof(sr4dof):
    roles = mass_only_parameters(sr4dof)
    assert {"dm23", "m_secondary"} <= roles
    assert not roles & {"Y1o", "L", "E", "k"}


def test_the_modulus_of_real_beams_is_structural_and_inertias_in_space_are_mass():
    # a section's `modulus` sets the stiffness: a sweep over it must rebuild the mechanism
    assert "E" not in mass_only_parameters(flexnet.load("leaf_guide"))
    assert not mass_only_parameters(flexnet.load("sr4dof_beams")) & {"E", "Ep", "nu"}
    # in space a stage's inertia is a list of principal values, each a mass field
    doc = yaml.safe_load((MECHANISMS / "leaf_guide_3d.yaml").read_text())
    doc["parameters"]["J"] = 1e-4
    doc["stages"]["stage"]["inertia"] = ["J", "2*J", "J"]
    roles = mass_only_parameters(flexnet.loads(yaml.safe_dump(doc)))
    assert "J" in roles and not roles & {"E", "nu", "L", "T", "H"}


def test_mass_only_parameters_of_xy_stage(xy_stage):
    roles = mass_only_parameters(xy_stage)
    assert set(SECONDARY_MASSES) <= roles
    assert "Ymso" not in roles


def test_mass_only_sweep_equals_rebuilding_the_mechanism(sr4dof):
    values = np.linspace(-0.05, 0.05, 9)
    result = sweep(sr4dof, "P", "X1", grid={"dm23": values}, progress=False)
    for k, dm23 in enumerate(values):
        rebuilt = sr4dof.with_parameters(dm23=float(dm23))
        group = _group(rebuilt, "P", "X1")
        M = rebuilt.linearize().M
        expected = analyze_chunk(group.K, M[None], group.Q, group.c)
        np.testing.assert_allclose(
            result.data["frequencies_hz"][k], expected["frequencies_hz"][0], rtol=1e-12
        )
        assert result.data["cnmp"][k] == expected["cnmp"][0]
        assert result.data["phase_drop_deg"][k] == expected["phase_drop_deg"][0]
        np.testing.assert_allclose(result.data["discriminant"][k], expected["discriminant"][0], rtol=1e-9)


def test_batched_mass_matrices_equal_the_linearized_ones(sr4dof):
    values = {"dm23": np.array([-0.05, 0.0, 0.03])}
    group = _group(sr4dof, "P", "X1")
    M = assemble_masses(sr4dof, group, values, 3)
    for k, dm23 in enumerate(values["dm23"]):
        expected = sr4dof.with_parameters(dm23=dm23).linearize().M
        # Entries that vanish exactly by symmetry come out as ~1e-19 roundoff in
        # one summation order and 0 in the other: compare relative to the largest.
        np.testing.assert_allclose(M[k], expected, rtol=1e-14, atol=1e-14 * np.abs(expected).max())


def test_structural_and_mass_parameters_in_one_grid(sr4dof):
    grid = {"Y1o": [0.03, 0.07], "m_secondary": [0.016, 0.02], "dm23": [0.0, 0.05]}
    result = sweep(sr4dof, "P", "X1", grid=grid, progress=False)
    assert result.shape == (2, 2, 2)
    assert list(result.axes) == ["Y1o", "m_secondary", "dm23"]
    for i, y1o in enumerate(grid["Y1o"]):
        for j, ms in enumerate(grid["m_secondary"]):
            for k, dm23 in enumerate(grid["dm23"]):
                mech = sr4dof.with_parameters(Y1o=y1o, m_secondary=ms, dm23=dm23)
                point = zeros(mech.linearize(), "P", "X1")
                _assert_matches_point(result.data, (i, j, k), point)
                assert np.sign(result.data["discriminant"][i, j, k]) == np.sign(point.discriminant)


def test_grid_order_is_first_axis_first(sr4dof):
    grid = {"dm23": [0.0, 0.05], "Y1o": [0.02, 0.05, 0.08]}
    result = sweep(sr4dof, "P", "X1", grid=grid, progress=False)
    swapped = sweep(sr4dof, "P", "X1", grid={"Y1o": grid["Y1o"], "dm23": grid["dm23"]}, progress=False)
    assert result.shape == (2, 3)
    np.testing.assert_array_equal(result.data["cnmp"], swapped.data["cnmp"].T)


# ------------------------------------------------------------ chunking
def test_chunking_does_not_change_results(sr4dof, xy_stage, xy_samples):
    grid = {"Y1o": [0.04, 0.06], "dm23": np.linspace(-0.05, 0.05, 11)}
    _assert_identical(
        sweep(sr4dof, "P", "X1", grid=grid, progress=False, shapes=True),
        sweep(sr4dof, "P", "X1", grid=grid, progress=False, shapes=True, chunk_size=7),
    )
    _assert_identical(
        sweep(xy_stage, "Fx", "Xms", samples=xy_samples, progress=False),
        sweep(xy_stage, "Fx", "Xms", samples=xy_samples, progress=False, chunk_size=7),
    )


def test_xy_chunk_working_set_stays_within_the_memory_budget(xy_stage):
    n = xy_stage.dof
    chunk = _chunk_size(n)
    assert chunk >= 1000  # large enough to amortize the per-chunk Python overhead
    # The planning estimate: 40 n×n float64 matrices per point.
    assert chunk * 40 * n * n * 8 <= MEMORY_BUDGET_BYTES
    # The real working set of one full chunk (mass assembly + analysis with
    # shapes), traced by numpy's allocator hooks; LAPACK workspaces are per
    # matrix and negligible.
    group = _group(xy_stage, "Fx", "Xms")
    values = {name: np.full(chunk, 0.01) for name in SECONDARY_MASSES}
    tracemalloc.start()
    try:
        M = assemble_masses(xy_stage, group, values, chunk)
        out = analyze_chunk(group.K, M, group.Q, group.c, shapes=True)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert out["frequencies_hz"].shape == (chunk, n)
    assert peak <= MEMORY_BUDGET_BYTES


def test_a_million_xy_samples_are_split_into_bounded_chunks(xy_stage):
    chunk = _chunk_size(xy_stage.dof)
    chunks = -(-1_000_000 // chunk)
    assert 1 < chunks < 1000  # bounded memory, without a Python loop per point


# ---------------------------------------------------------- result files
@pytest.mark.parametrize("suffix", [".nc", ".json"])
def test_save_and_load_round_trip(tmp_path, sr4dof_map, suffix):
    path = str(tmp_path / f"map{suffix}")
    sr4dof_map.save(path)
    loaded = SweepResult.load(path)
    assert (loaded.mechanism, loaded.input, loaded.output) == ("sr4dof", "P", "X1")
    assert list(loaded.axes) == ["Y1o", "dm23"]
    for name, values in sr4dof_map.axes.items():
        np.testing.assert_array_equal(loaded.axes[name], values)
    for name, values in sr4dof_map.data.items():
        np.testing.assert_array_equal(loaded.data[name], values, err_msg=name)
    assert loaded.elapsed_s == sr4dof_map.elapsed_s


def test_save_and_load_round_trip_of_samples(tmp_path, xy_stage, xy_samples):
    result = sweep(xy_stage, "Fx", "Xms", samples=xy_samples, progress=False, shapes=True)
    for suffix in (".nc", ".json"):
        path = str(tmp_path / f"tolerance{suffix}")
        result.save(path)
        loaded = SweepResult.load(path)
        for name, values in result.data.items():
            np.testing.assert_array_equal(loaded.data[name], values, err_msg=f"{suffix} {name}")
        for name, values in xy_samples.items():
            np.testing.assert_array_equal(loaded.samples[name], values, err_msg=f"{suffix} {name}")


def test_csv_has_one_row_per_point_with_equal_values(tmp_path, sr4dof_map):
    import csv

    path = tmp_path / "map.csv"
    sr4dof_map.save(str(path))
    with open(path, newline="") as fh:
        assert fh.readline().startswith(
            "# flexnet sweep; mechanism=sr4dof; input=P; output=X1; axes=Y1o,dm23"
        )
        rows = list(csv.DictReader(fh))
    assert len(rows) == sr4dof_map.points
    freq = sr4dof_map.data["frequencies_hz"].reshape(-1, 4)
    k = 0
    for i, y1o in enumerate(sr4dof_map.axes["Y1o"]):
        for j, dm23 in enumerate(sr4dof_map.axes["dm23"]):
            row = rows[k]
            assert float(row["Y1o"]) == y1o and float(row["dm23"]) == dm23
            assert int(row["cnmp"]) == sr4dof_map.data["cnmp"][i, j]
            assert float(row["discriminant"]) == sr4dof_map.data["discriminant"][i, j]
            assert float(row["phase_drop_deg"]) == sr4dof_map.data["phase_drop_deg"][i, j]
            assert [float(row[f"f{m + 1}_hz"]) for m in range(4)] == freq[k].tolist()
            k += 1


def test_csv_reloads_a_grid_and_samples(tmp_path, sr4dof_map, xy_samples):
    loaded = SweepResult.load(str(_saved(sr4dof_map, tmp_path / "map.csv")))
    assert list(loaded.axes) == ["Y1o", "dm23"]
    for name, values in sr4dof_map.axes.items():
        np.testing.assert_array_equal(loaded.axes[name], values)
    for name, values in sr4dof_map.data.items():
        np.testing.assert_array_equal(loaded.data[name], values, err_msg=name)
    xy = flexnet.load(XY_STAGE, Ymso=0.05)
    result = sweep(xy, "Fx", "Xms", samples=xy_samples, progress=False)
    again = SweepResult.load(str(_saved(result, tmp_path / "xy.csv")))
    for name, values in xy_samples.items():
        np.testing.assert_array_equal(again.samples[name], values)
    np.testing.assert_array_equal(again.data["cnmp"], result.data["cnmp"])


def _saved(result, path):
    result.save(str(path))
    return path


def test_json_contract(sr4dof_map):
    doc = json.loads(json.dumps(sr4dof_map.to_json()))
    assert doc["axes"] == {"Y1o": SR4DOF_GRID["Y1o"], "dm23": SR4DOF_GRID["dm23"]}
    assert doc["cnmp"] == sr4dof_map.data["cnmp"].tolist()
    assert doc["discriminant"] == sr4dof_map.data["discriminant"].tolist()
    assert doc["points"] == 12


# ---------------------------------------------------------------- Dask
@pytest.mark.skipif(
    importlib.util.find_spec("distributed") is None,
    reason="dask.distributed is not installed (the optional `dask` extra)",
)
def test_dask_backend_equals_in_process_bit_for_bit(sr4dof):
    from dask.distributed import Client, LocalCluster

    grid = {"Y1o": [0.03, 0.05, 0.07], "dm23": np.linspace(-0.05, 0.05, 7)}
    local = sweep(sr4dof, "P", "X1", grid=grid, shapes=True, progress=False, chunk_size=5)
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        distributed = sweep(
            sr4dof,
            "P",
            "X1",
            grid=grid,
            shapes=True,
            progress=False,
            chunk_size=5,
            backend="dask",
            client=client,
        )
        workers = {w for w in client.run(lambda: 0)}
    assert len(workers) == 2
    _assert_identical(local, distributed)
    assert local.data["cnmp"].any()  # the compared sweep crosses the CNMP region


def test_identically_zero_channel_points_are_flagged_not_given_zeros():
    """At Yo = 0 the DPFM's parasitic X output does not respond to the Y drive at all."""
    mech = flexnet.load(MECHANISMS / "dpfm.yaml")
    result = sweep(mech, "Fy", "Xp", grid={"Yo": np.linspace(0.0, 0.08, 5)}, progress=False)
    assert result.data["zero_channel"].tolist() == [True, False, False, False, False]
    assert np.isnan(result.data["discriminant"][0])
    assert any("identically zero" in n for n in result.notes)
    for k, y in enumerate(result.axes["Yo"][1:], start=1):
        z = zeros(mech.with_parameters(Yo=float(y)).linearize(), "Fy", "Xp")
        assert result.data["cnmp"][k] == z.classes["CNMP"]
        assert result.data["mmp"][k] == z.classes["MMP"] + 2 * len(z.cancellations)


def test_sweep_agrees_with_pointwise_zeros_on_random_mechanisms():
    """Random mechanisms include channels whose deflated mass pencil is singular
    (c M⁻¹ Q = 0): those go through the per-point fallback; all must agree."""
    from flexnet.checks.random_mechanisms import random_mechanism

    checked = 0
    for seed in range(40):
        mech = random_mechanism(seed).load()
        model = mech.linearize()
        name = next(iter(mech.parameters), None)
        for i in mech.data.inputs:
            for o in mech.data.outputs:
                if name is None:
                    continue
                value = mech.parameters[name]
                result = sweep(mech, i, o, grid={name: [value]}, progress=False)
                try:
                    z = zeros(model, i, o)
                except flexnet.ModelError:
                    assert result.data["zero_channel"].ravel()[0]
                    continue
                assert result.data["cnmp"].ravel()[0] == z.classes["CNMP"], (seed, i, o)
                checked += 1
    assert checked >= 30


# ------------------------------------- sweep classes = zeros classes (issue 13)
def _point_classes(model, i, o) -> tuple[int, ...] | None:
    """(CNMP, RNMP, MMP as invariant zeros, indeterminate) of analysis.zeros; None for G ≡ 0."""
    try:
        z = zeros(model, i, o)
    except flexnet.ModelError:
        return None
    c = z.classes
    return (c["CNMP"], c["RNMP"], c["MMP"] + 2 * len(z.cancellations), c["indeterminate"])


def _sweep_classes(data, k) -> tuple[int, ...] | None:
    if data["zero_channel"].ravel()[k]:
        return None
    return tuple(int(data[name].ravel()[k]) for name in ("cnmp", "rnmp", "mmp", "indeterminate"))


def _assert_sweep_matches_zeros(mech, i, o, grid) -> None:
    result = sweep(mech, i, o, grid=grid, progress=False)
    flat = {name: v.ravel() for name, v in zip(grid, np.meshgrid(*grid.values(), indexing="ij"))}
    for k in range(result.points):
        point = mech.with_parameters(**{name: float(v[k]) for name, v in flat.items()})
        expected = _point_classes(point.linearize(), i, o)
        assert _sweep_classes(result.data, k) == expected, (
            mech.name,
            i,
            o,
            {n: v[k] for n, v in flat.items()},
        )


@pytest.mark.parametrize("channel", [("Fx", "Xms"), ("Fy", "Yms"), ("Fy", "Xms")])
def test_sweep_and_zeros_agree_at_the_xy_stages_repeated_modes(channel):
    """At Ymso = 0 the XY stage's X and Y modes have equal frequencies and the
    Y modes are cancelled from an X channel: the invariant-zero pencil has
    double zeros on the imaginary axis there (which the sweep once called
    indeterminate).  Both paths must give the classes of the minimal form."""
    xy = flexnet.load(XY_STAGE)
    m = flexnet.analysis.modes(xy.linearize())
    f = np.sort(m.frequencies_hz)
    assert np.any(np.diff(f) <= 1e-8 * f[1:])  # the point really has repeated modes
    _assert_sweep_matches_zeros(xy, *channel, {"Ymso": [0.0, 0.02], "dma": [0.0, 0.03]})


def test_sweep_and_zeros_agree_on_the_symmetric_sr4dof():
    """dm23 = 0: mode 4 is cancelled from P → X1 at every Y1o, and modes 3 and 4
    cross near Y1o = 6.3 % (docs/theory.md §10), where the cancelled mode's
    zero meets the channel's."""
    sr4dof = flexnet.load(SR4DOF)
    _assert_sweep_matches_zeros(sr4dof, "P", "X1", {"Y1o": np.linspace(0.0, 0.1, 41), "dm23": [0.0]})


def test_sweep_and_zeros_agree_on_random_mechanisms_and_parameters():
    """Random mechanisms, every declared channel, at random values of their parameters."""
    from flexnet.checks.random_mechanisms import random_mechanism

    rng = np.random.default_rng(13)
    compared = 0
    for seed in range(60):
        mech = random_mechanism(seed).load()
        name = next(iter(mech.parameters), None)
        if name is None:
            continue
        values = mech.parameters[name] * rng.uniform(0.8, 1.2, 3)
        for i in mech.data.inputs:
            for o in mech.data.outputs:
                _assert_sweep_matches_zeros(mech, i, o, {name: values})
                compared += 3
    assert compared >= 300


def test_blocks_the_channel_does_not_touch_give_their_frequencies_and_cancel():
    # sr4dof_3d at an in-plane operating point: K and M couple none of its 11 in-plane
    # coordinates to its 9 out-of-plane ones (exact zeros, by its symmetry about z = 0),
    # and the in-plane channel P -> X1 is analysed on its own block.  The same system
    # turned by a random orthogonal change of coordinates couples everything (one
    # block, the full analysis): the same frequencies, zeros and classes, the
    # transfer function being invariant.  Both backward stable at condition ~1e6:
    # frequencies to 1e-9, zeros to 1e-7 relative
    mech = flexnet.load(MECHANISMS / "sr4dof_3d.yaml", Y1o=0.05)
    group = _group(mech, "P", "X1", mass_parameters={"dm23"})
    # off the symmetric dm23 = 0, where a mode's exact cancellation is roundoff's to decide
    M = assemble_masses(mech, group, {"dm23": np.array([-0.05, -0.02, 0.01, 0.03, 0.05])}, 5)
    assert sorted(b.size for b in decoupled_blocks(group.K, M)) == [9, 11]
    turn = np.linalg.qr(np.random.default_rng(3).standard_normal((mech.dof, mech.dof)))[0]
    K2, M2 = turn.T @ group.K @ turn, turn.T @ M @ turn
    assert len(decoupled_blocks(K2, M2)) == 1
    split = analyze_chunk(group.K, M, group.Q, group.c, zeros=True)
    whole = analyze_chunk(K2, M2, turn.T @ group.Q, group.c @ turn, zeros=True)
    np.testing.assert_allclose(split["frequencies_hz"], whole["frequencies_hz"], rtol=1e-9)
    for key in ("cnmp", "rnmp", "mmp", "indeterminate"):
        np.testing.assert_array_equal(split[key], whole[key])
    for a, b in zip(split["u"], whole["u"]):
        a, b = np.sort_complex(a[np.isfinite(a)]), np.sort_complex(b[np.isfinite(b)])
        np.testing.assert_allclose(a, b, rtol=1e-7)
