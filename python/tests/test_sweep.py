"""sweep and read_sweep: a sweep run from Python holds the rows coni sweep writes."""

import numpy as np
import pytest

import coni
from conftest import run_coni

SWEEP = """name: python-sweep
scheme: fixed-point
point_N_m: [0.0, 0.0, 2.0]
r_m: {from: 0.5, to: 1.0, step: 0.5}
v_mps: {from: 0.5, to: 0.5, step: 0.1}
omega_radps: {from: 0.5, to: 0.5, step: 0.1}
seeds: 1
first_seed: 1
duration_s: 0.5
profile: paper
motion_type: circle
fail_above_m: 0.30
"""


@pytest.fixture
def sweep_file(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text(SWEEP)
    return path


def test_sweep_equals_coni_sweep(tmp_path, coni_bin, sweep_file):
    """The same runs with the same rows, timing columns aside (coni sweep compare's judgement),
    and every row's r as the grid gives it."""
    cli = tmp_path / "cli.csv"
    run_coni(coni_bin, "sweep", sweep_file, "-o", cli, "--jobs", "1", "--no-progress")
    results = coni.sweep(sweep_file, tmp_path / "py.csv", jobs=2)
    assert results.summary["flown"] == 2 and results.summary["failed"] == 0
    assert run_coni(coni_bin, "sweep", "compare", cli, tmp_path / "py.csv").returncode == 0
    read = coni.read_sweep(cli)
    assert len(read) == len(results) == 2
    # Rows are appended as runs finish: two jobs may write them in either order.
    cli_rows, py_rows = np.sort(read.rows, order="run"), np.sort(results.rows, order="run")
    np.testing.assert_array_equal(cli_rows["r_m"], [0.5, 1.0])
    for column in read.columns:
        if not coni._coni._is_timing_column(column) and column != "check":
            np.testing.assert_array_equal(cli_rows[column], py_rows[column], err_msg=column)
    assert results.spec["name"] == "python-sweep"


def test_sweep_resumes(tmp_path, sweep_file):
    """Run again on its results, a sweep flies nothing: every run is there."""
    path = tmp_path / "results.csv"
    coni.sweep(sweep_file, path, max_runs=1)
    again = coni.sweep(sweep_file, path)
    assert again.summary["skipped"] == 1 and again.summary["flown"] == 1
    assert coni.sweep(sweep_file, path).summary["flown"] == 0


def test_sweep_without_a_results_file(sweep_file):
    """Without a results file the rows come back all the same (from a temporary one)."""
    results = coni.sweep(sweep_file, max_runs=1)
    assert len(results) == 1 and results.summary["flown"] == 1 and results["failed"].tolist() == [0]


def test_sweep_errors(tmp_path, sweep_file):
    with pytest.raises(coni.InputError, match="shard"):
        coni.sweep(sweep_file, tmp_path / "r.csv", shard="3/2")
