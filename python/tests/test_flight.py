"""fly and read_log: a flight flown from Python is coni fly's, bit for bit, and its log reads back."""

import json
import threading

import numpy as np
import pytest

import coni
from conftest import run_coni


def without_timing(metrics: dict) -> dict:
    """The metrics without the measured CPU times, which differ between any two runs."""
    return {k: v for k, v in metrics.items() if k not in coni.TIMING_METRICS}


def split_log(path):
    """A log file's format line, run record (without timing), column names and rows of fields (text)."""
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# format: ") and lines[1].startswith("# run: ")
    run = without_timing(json.loads(lines[1][len("# run: "):]))
    columns = lines[2].split(",")
    rows = [line.split(",") for line in lines[3:]]
    return lines[0], run, columns, rows


# Every input of coni fly that the Python call names, both ways.
FLY_OPTIONS = dict(motion="circle", v=1.0, omega=0.5, seed=7, duration=1.5, profile="realistic",
                   overrides={"controller.weights.thrust": 2.0, "localisation.latency_s": 0.01})
FLY_ARGUMENTS = ["--motion", "circle", "--v", "1", "--omega", "0.5", "--seed", "7", "--duration", "1.5", "--profile",
                 "realistic", "--set", "controller.weights.thrust=2.0", "--set", "localisation.latency_s=0.01"]


def test_fly_equals_coni_fly_bit_for_bit(tmp_path, coni_bin, short_landing):
    """Every column of every row but the CPU times is the same text in both logs (so the same
    double), and so is every metric of coni fly --json: the same library code ran."""
    cli_log = tmp_path / "cli.csv"
    cli = run_coni(coni_bin, "fly", "--ref", short_landing, *FLY_ARGUMENTS, "-o", cli_log, "--json")
    flight = coni.fly(str(short_landing), **FLY_OPTIONS)
    py_log = tmp_path / "py.csv"
    flight.write_log(py_log)

    cli_format, cli_run, cli_columns, cli_rows = split_log(cli_log)
    py_format, py_run, py_columns, py_rows = split_log(py_log)
    assert py_format == cli_format
    assert py_columns == cli_columns
    assert py_run == cli_run
    timing = {cli_columns.index(name) for name in coni.TIMING_LOG_COLUMNS}
    assert len(py_rows) == len(cli_rows) == 150  # 1.5 s at 100 Hz: the flight is long enough to mean something
    for number, (py_row, cli_row) in enumerate(zip(py_rows, cli_rows)):
        differing = [cli_columns[i] for i in range(len(cli_row)) if i not in timing and py_row[i] != cli_row[i]]
        assert not differing, f"row {number}: {differing}"
    assert without_timing(flight.metrics) == without_timing(json.loads(cli.stdout))


def test_fixed_point_equals_coni_fly(coni_bin):
    """A point flown from Python reports what coni fly --point reports."""
    cli = run_coni(coni_bin, "fly", "--point", "-1,0,2", "--duration", "0.5", "--json")
    flight = coni.fly((-1, 0, 2), duration=0.5)
    assert without_timing(flight.metrics) == without_timing(json.loads(cli.stdout))
    assert flight.passed == json.loads(cli.stdout)["passed"]


def test_flight_log_equals_the_log_read_back(tmp_path, short_landing):
    """Flight.log is the log coni would write, read by the one reader: equal to read_log of the
    written file in every column, NaN where NaN."""
    flight = coni.fly(short_landing, duration=0.5, seed=3)
    path = tmp_path / "log.csv"
    flight.write_log(path)
    read = coni.read_log(path)
    assert read.columns == flight.log.columns == tuple(coni.FLIGHT_LOG_COLUMNS)
    for column in read.columns:
        np.testing.assert_array_equal(read[column], flight.log[column], err_msg=column)
    assert read.run["inputs"]["seed"] == 3 and read.run["steps"] == 50


def quaternion_to_matrix(w, x, y, z):
    """R(q) of unit quaternions (w, x, y, z), one 3x3 matrix per row (Hamilton)."""
    r = np.empty((len(w), 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - w * z)
    r[:, 0, 2] = 2 * (x * z + w * y)
    r[:, 1, 0] = 2 * (x * y + w * z)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - w * x)
    r[:, 2, 0] = 2 * (x * z - w * y)
    r[:, 2, 1] = 2 * (y * z + w * x)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def test_e_true_recomputed_from_the_world_columns(tmp_path, coni_bin, short_landing):
    """e_true = |R_NW (t_B - t_N) - p_ref| from the log's world columns alone (docs/conventions.md)
    equals the log's e_true column and its mean the metric mean_true_error_m. The tolerance:
    the log prints 17 significant digits, so each world value is exact to ~1e-16 relative and
    positions of a few metres give ~1e-15 m; 1e-9 m leaves room for the rotation's rounding
    while a wrong sign or frame would be off by centimetres at least."""
    path = tmp_path / "circle.csv"
    run_coni(coni_bin, "fly", "--ref", short_landing, "--motion", "circle", "--v", "1.5", "--omega", "0.6", "-o", path)
    log = coni.read_log(path)
    rows = log.rows
    d_W = np.stack([rows[f"quad_w_p{a}"] - rows[f"target_w_p{a}"] for a in "xyz"], axis=1)
    R_WN = quaternion_to_matrix(*(rows[f"target_w_q{c}"] for c in "wxyz"))
    p_N = np.einsum("nji,nj->ni", R_WN, d_W)  # R_NW d = R_WN^T d
    p_ref = np.stack([rows[f"ref_p{a}"] for a in "xyz"], axis=1)
    e_true = np.linalg.norm(p_N - p_ref, axis=1)
    assert np.max(np.abs(e_true - rows["e_true"])) < 1e-9
    assert abs(e_true.mean() - log.run["mean_true_error_m"]) < 1e-9
    # The target moved: the test would not tell N from W on a still target.
    assert np.ptp(rows["target_w_px"]) > 0.5


def test_errors_carry_the_cli_message(coni_bin, short_landing):
    """A user's error is coni.InputError (a ValueError) with coni fly's one-line message."""
    cli = run_coni(coni_bin, "fly", "--ref", short_landing, "--profile", "nope", check=False)
    assert cli.returncode == 2
    with pytest.raises(coni.InputError) as raised:
        coni.fly(short_landing, profile="nope")
    assert isinstance(raised.value, ValueError)
    assert cli.stderr == f"coni fly: {raised.value}\n"
    assert "\n" not in str(raised.value)
    cli = run_coni(coni_bin, "fly", "--ref", short_landing, "--set", "controller.horizon_s=-1", check=False)
    with pytest.raises(coni.InputError) as raised:
        coni.fly(short_landing, overrides={"controller.horizon_s": -1})
    assert cli.stderr == f"coni fly: {raised.value}\n"
    with pytest.raises(coni.InputError, match="no-such.csv"):
        coni.read_log("no-such.csv")


def test_fly_releases_the_gil(short_landing):
    """While a flight flies in one thread, another runs Python: with the GIL held it could not
    until the flight had returned, and would find the flying thread ended."""
    started = threading.Event()

    def flying():
        started.set()
        coni.fly(short_landing, duration=2.0)

    thread = threading.Thread(target=flying)
    thread.start()
    started.wait()
    total = sum(range(1000))  # Python work: needs the GIL
    alive = thread.is_alive()
    thread.join()
    assert total == 499500 and alive


def test_to_pandas(short_landing):
    """The log as a DataFrame has the log's columns and rows (only where pandas is installed)."""
    pytest.importorskip("pandas")
    flight = coni.fly(short_landing, duration=0.3)
    frame = flight.to_pandas()
    assert list(frame.columns) == list(coni.FLIGHT_LOG_COLUMNS) and len(frame) == 30
    np.testing.assert_array_equal(frame["e"].to_numpy(), flight.log["e"])


def test_playback_page(tmp_path, short_landing):
    """Flight.playback writes the page coni fly --playback writes: one self-contained HTML file."""
    flight = coni.fly(short_landing, duration=0.3)
    page = tmp_path / "flight.html"
    flight.playback(page)
    text = page.read_text()
    assert text.startswith("<!DOCTYPE html>") and "short-landing" in text
