"""coni from Python: author, check and fly CoNi-MPC references with numpy arrays.

The functions here run the same library code as the ``coni`` command line (``coni author``,
``coni check``, ``coni fly``), so the same inputs give the same results bit for bit. A user's
error raises :class:`InputError` (a ``ValueError``) with the command line's one-line message;
any other failure inside the libraries is a bug and raises ``RuntimeError``.

Frames and units are those of ``docs/conventions.md``: N is the target vehicle's frame, B the
quadrotor's, W the world; names carry their unit (``px`` in m, ``T`` in m/s^2).
"""

import json as _json
import math as _math
import os as _os
import warnings as _warnings

import numpy as _np

from . import _coni
from ._coni import (
    FLIGHT_LOG_COLUMNS,
    REFERENCE_COLUMNS,
    InputError,
    Reference,
    parse_reference,
    read_reference,
)

__all__ = [
    "FLIGHT_LOG_COLUMNS",
    "REFERENCE_COLUMNS",
    "TIMING_LOG_COLUMNS",
    "TIMING_METRICS",
    "CheckReport",
    "Flight",
    "FlightLog",
    "InputError",
    "OnboardController",
    "Reference",
    "SweepResults",
    "author",
    "check",
    "fly",
    "parse_reference",
    "read_log",
    "read_reference",
    "read_sweep",
    "sweep",
]

# The measured CPU wall times of a flight (metrics keys, log columns): the only values that
# differ between two flights of the same inputs.
TIMING_METRICS = ("solver_time_us", "onboard_time_us")
TIMING_LOG_COLUMNS = ("solver_time_us", "input_time_us", "step_time_us")


def _override_texts(overrides) -> list[str]:
    """``--set KEY=VALUE`` texts from a dict {key: value} (or a list of "KEY=VALUE" texts)."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        texts = []
        for key, value in overrides.items():
            if isinstance(value, bool):
                value = "true" if value else "false"
            elif isinstance(value, float):
                value = repr(value)
            elif isinstance(value, (list, tuple)):
                value = "[" + ",".join(repr(x) if isinstance(x, float) else str(x) for x in value) + "]"  # as typed on a command line
            texts.append(f"{key}={value}")
        return texts
    if isinstance(overrides, str):
        raise TypeError("overrides: expected a dict {key: value} or a list of 'KEY=VALUE' texts, got a str")
    return [str(text) for text in overrides]


def _path(value) -> str | None:
    return None if value is None else _os.fspath(value)


def author(spec, overrides=None, *, accept_unconverged: bool = False) -> Reference:
    """Authors a reference from a trajectory spec, as ``coni author SPEC.yaml -o REF.csv`` does.

    ``spec`` is a path to a spec YAML (docs/trajectory-spec.md) or a dict with its keys
    (nested dicts for its sections). ``overrides`` ({key: value} or ["KEY=VALUE", ...]) are
    ``--set`` overrides applied over it. A spec whose optimiser does not converge raises
    InputError unless ``accept_unconverged`` (its iterate, made feasible, is returned). The
    author's warnings are issued as Python warnings.
    """
    if isinstance(spec, dict):
        path, text = "", _json.dumps(spec)  # JSON is a YAML flow mapping
    else:
        path, text = _os.fspath(spec), ""
    reference, warnings = _coni._author(path, text, _override_texts(overrides), accept_unconverged)
    for warning in warnings:
        _warnings.warn(f"coni author: {warning}", stacklevel=2)
    return reference


class CheckReport:
    """What ``coni check`` reports of a reference.

    ``limits`` maps each limit to {"value", "time_s", "bound"} (the worst sample, when it
    happens, and the bound applied; a bound of 0 for speed or acceleration means none);
    ``violations`` lists each broken limit at its worst sample; ``inconsistency`` is the first
    place where the columns disagree (None: they agree); ``scene`` (with a scene) holds each
    ring's passes and clearance, each box's clearance and the scene's failures.
    """

    def __init__(self, report: dict):
        self.limits: dict = report["limits"]
        self.violations: list = report["violations"]
        self.inconsistency = report["inconsistency"]
        self.scene = report["scene"]
        self.feasible: bool = report["feasible"]

    @property
    def passed(self) -> bool:
        """Feasible, and clear of the scene when one was checked (coni check's exit 0)."""
        return self.feasible and (self.scene is None or self.scene["passed"])

    def __repr__(self) -> str:
        state = "passed" if self.passed else "FAILED"
        return f"<coni.CheckReport {state}: {len(self.violations)} violations>"


def check(reference, limits=None, scene=None, *, vehicle=None, margin_m=None) -> CheckReport:
    """Checks a reference (a Reference or a path) as ``coni check REF.csv`` does.

    Thrust and rate bounds default to the vehicle's (``vehicle``: paper, realistic or a
    vehicle YAML; the paper's by default), speed and acceleration to those the reference was
    authored under; ``limits`` ({"thrust_max_mps2": 15.0, ...}) replaces any of them. With
    ``scene`` (a scene YAML), also the quadrotor's clearance to every ring and box along it
    (``margin_m`` replaces the scene's margin).
    """
    if not isinstance(reference, Reference):
        reference = read_reference(_os.fspath(reference))
    given = {str(k): float(v) for k, v in (limits or {}).items()}
    report = _coni._check(reference, "" if vehicle is None else _os.fspath(vehicle), given,
                          "" if scene is None else _os.fspath(scene), margin_m)
    return CheckReport(report)


def _pandas(array):
    try:
        import pandas
    except ImportError as error:  # optional: Debian's python3-pandas
        raise ImportError("to_pandas() needs pandas (Debian: python3-pandas)") from error
    return pandas.DataFrame(array)


class FlightLog:
    """A flight log (docs/flight-log.md), read by coni's one flight-log reader.

    ``rows`` is a numpy structured array, one float64 field a column named as the CSV's
    (``quad_w_px``, ``rel_est_px``, ``e``, ...; ``solver_status`` holds its status code);
    ``run`` is the log's ``# run:`` record (inputs and metrics) as a dict, None when absent.
    A real flight's log (coni onboard) has no truth columns.
    """

    def __init__(self, rows, run_json: str):
        self.rows = rows
        self.run = _json.loads(run_json) if run_json else None

    @property
    def columns(self) -> tuple:
        return self.rows.dtype.names

    def __getitem__(self, column: str):
        return self.rows[column]

    def __len__(self) -> int:
        return len(self.rows)

    def to_pandas(self):
        """The rows as a pandas DataFrame (needs pandas)."""
        return _pandas(self.rows)


def read_log(path) -> FlightLog:
    """Reads a flight log (coni fly -o, coni onboard -o); an InputError names file, line and column."""
    rows, run_json = _coni._read_log(_os.fspath(path))
    return FlightLog(rows, run_json)


class Flight:
    """A flight flown by :func:`fly`.

    ``metrics`` is the object ``coni fly --json`` prints (inputs, the errors e, e_true,
    e_x0, the outcome, touchdown, solver and onboard time, ...; ``passed`` against
    ``fail_above_m``); ``log`` its flight log as a :class:`FlightLog`, read back from the CSV
    coni would write, so that it equals ``read_log`` of ``write_log``'s file.
    """

    def __init__(self, run, fail_above_m: float):
        self._run = run
        self.metrics: dict = _json.loads(run.fly_json(fail_above_m))
        self._log = None

    @property
    def inputs(self) -> dict:
        return self.metrics["inputs"]

    @property
    def passed(self) -> bool:
        """coni fly's exit 0: the flight succeeded and its mean e is within fail_above_m."""
        return self.metrics["passed"]

    @property
    def log(self) -> FlightLog:
        if self._log is None:
            rows, run_json = self._run.log_rows()
            self._log = FlightLog(rows, run_json)
        return self._log

    def to_pandas(self):
        """The log's rows as a pandas DataFrame (needs pandas)."""
        return self.log.to_pandas()

    def write_log(self, path) -> None:
        """Writes the flight log as ``coni fly -o`` does (atomically)."""
        self._run.write_log(_os.fspath(path))

    def playback(self, path, log_name: str = "coni fly") -> None:
        """Writes the flight's playback page (``coni fly --playback``), one self-contained HTML file."""
        self._run.write_playback(_os.fspath(path), log_name)

    def __repr__(self) -> str:
        m = self.metrics
        e = m["mean_error_m"]
        e_text = "n/a" if e is None else f"{e:.4f} m"
        return f"<coni.Flight {m['outcome']['status']}: {m['steps']} steps, mean e {e_text}>"


def fly(target, *, motion=None, v=None, omega=None, profile=None, vehicle=None, controller=None,
        controller_config=None, sim_config=None, seed=None, duration=None, overrides=None,
        force: bool = False, fail_above: float = 0.30) -> Flight:
    """Flies CoNi-MPC in closed loop against the world-frame simulation, as ``coni fly``.

    ``target`` is a Reference or a reference file's path (the fixed plan, ``--ref``) or a
    point (x, y, z) of N in metres to hold (the fixed point, ``--point``). The keywords are
    coni fly's options: ``motion`` (still, circle, s-curve, random, deck), ``v`` (m/s) and
    ``omega`` (rad/s) the target's speed and yaw rate, ``profile`` (ideal, paper, realistic),
    ``vehicle``, ``controller`` (a preset: default, baseline), ``controller_config`` and
    ``sim_config`` (YAML files), ``seed``, ``duration`` (s), ``overrides`` ({key: value} or
    ["KEY=VALUE", ...], ``--set``: keys under ``controller.`` go to the controller),
    ``force`` and ``fail_above`` (m). The GIL is released while it flies.
    """
    reference_path = reference = point = None
    if isinstance(target, Reference):
        reference = target
    elif isinstance(target, (str, _os.PathLike)):
        reference_path = _os.fspath(target)
    else:
        point = [float(x) for x in target]
    if not (isinstance(fail_above, (int, float)) and 0.0 < fail_above <= 100.0):
        raise InputError(f"fail_above: must be in (0, 100] m, got {fail_above}")
    run = _coni._fly(reference_path, reference, point, motion, None if duration is None else float(duration), None,
                     force, profile, _path(vehicle), _path(sim_config), seed,
                     None if v is None else float(v), None if omega is None else float(omega),
                     _override_texts(overrides), controller, _path(controller_config))
    return Flight(run, float(fail_above))



def _vector(value, size: int, what: str) -> _np.ndarray:
    array = _np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise InputError(f"{what}: expected {size} numbers, got shape {array.shape}")
    return array


class OnboardController:
    """CoNi-MPC as a vehicle runs it (onboard/, docs/onboard.md), for a loop of your own.

    Feed it the inputs as they arrive (``add_imu``: the target IMU's raw samples;
    ``add_measurement``: the relative localisation's), each with the time it describes
    (``stamp_s``) and its arrival, then call ``step`` once a control period. ``controller``
    is a preset (default, baseline), ``controller_config`` a YAML over it, ``overrides``
    its keys ({key: value}, no ``controller.`` prefix); ``vehicle`` (paper, realistic or a
    vehicle YAML) is the vehicle flown, whose limits bound the commands; ``command_delay_s``
    the known mean delay from a step to when its command applies.
    """

    def __init__(self, vehicle=None, controller=None, *, controller_config=None, overrides=None,
                 command_delay_s: float = 0.0):
        self._controller = _coni._OnboardController("" if vehicle is None else _os.fspath(vehicle), controller,
                                                    _path(controller_config), _override_texts(overrides),
                                                    float(command_delay_s))

    @property
    def modelled_vehicle(self) -> str:
        """The name of the vehicle the controller models."""
        return self._controller.modelled_vehicle

    @property
    def horizon(self) -> int:
        """The number of shooting intervals of the MPC's horizon."""
        return self._controller.horizon

    def add_imu(self, stamp_s: float, arrival_s: float, f_N_mps2, rate_N_radps) -> None:
        """A raw target-IMU sample: specific force f (m/s^2) and body rate Omega (rad/s), in N."""
        self._controller.add_imu(float(stamp_s), float(arrival_s), _vector(f_N_mps2, 3, "f_N_mps2"),
                                 _vector(rate_N_radps, 3, "rate_N_radps"))

    def add_measurement(self, stamp_s: float, arrival_s: float, p_N_m, v_N_mps, q_NB) -> None:
        """A relative measurement: position (m), velocity dp/dt (m/s), attitude q_NB (w, x, y, z), in N."""
        self._controller.add_measurement(float(stamp_s), float(arrival_s), _vector(p_N_m, 3, "p_N_m"),
                                         _vector(v_N_mps, 3, "v_N_mps"), _vector(q_NB, 4, "q_NB"))

    def step(self, t_s: float, target, p_N_m, v_N_mps, q_NB, f_N_mps2=(0.0, 0.0, 9.81), rate_N_radps=(0.0, 0.0, 0.0),
             beta_N_radps2=(0.0, 0.0, 0.0)) -> dict:
        """The control step at time ``t_s``: the command and what the step ran on.

        ``target`` is a Reference (the fixed plan) or a point (x, y, z) of N (the fixed point).
        The newest measurement (p, v, q_NB) and the filtered IMU (f, Omega, beta) are the
        paper's inputs, used when the estimator is off or not yet valid. Returns a dict:
        ``thrust_mps2``, ``rate_B_radps`` (the command), ``status``, ``fallback``,
        ``sqp_iterations``, ``qp_iterations``, ``from_estimator``, ``state_time_s``, the MPC's
        x0 (``x0_p_N_m``, ``x0_v_N_mps``, ``x0_q_NB``) and ``specific_force_bias_N_mps2``.
        The GIL is released while it solves.
        """
        return self._controller.step(float(t_s), target, _vector(p_N_m, 3, "p_N_m"), _vector(v_N_mps, 3, "v_N_mps"),
                                     _vector(q_NB, 4, "q_NB"), _vector(f_N_mps2, 3, "f_N_mps2"),
                                     _vector(rate_N_radps, 3, "rate_N_radps"), _vector(beta_N_radps2, 3, "beta_N_radps2"))


def _typed_column(fields: list):
    """A results column's text as numbers where every field is one (int64, else float64 with
    NaN for an empty or null field), as bool where every field is true or false, else as str."""
    if fields and all(f in ("true", "false") for f in fields):
        return _np.array([f == "true" for f in fields], dtype=bool)
    try:
        return _np.array([int(f) for f in fields], dtype=_np.int64)
    except ValueError:
        pass
    try:
        return _np.array([_math.nan if f in ("", "null") else float(f) for f in fields], dtype=float)
    except ValueError:
        return _np.array(fields, dtype=str)


class SweepResults:
    """A sweep's results file (docs/sweeps.md), read by coni's reader.

    ``rows`` is a numpy structured array, one field a column named as the file's (the run's
    inputs, every metric of ``coni fly --json`` flattened, ``failed``, ``wall_s``): numbers as
    int64 or float64 (NaN where null), true/false as bool, text as str. ``header`` holds the
    file's header (spec hash, shard, grid size), ``spec`` the sweep spec it ran, as a dict;
    ``summary`` (from :func:`sweep`) what the run did: runs, skipped, flown, failed, jobs.
    """

    def __init__(self, columns, rows, header, summary=None):
        fields = list(zip(*rows)) if rows else [[] for _ in columns]
        arrays = [_typed_column(list(f)) for f in fields]
        self.rows = _np.empty(len(rows), dtype=[(c, a.dtype) for c, a in zip(columns, arrays)])
        for column, array in zip(columns, arrays):
            self.rows[column] = array
        self.header: dict = header
        self.spec: dict = _json.loads(header["spec_json"]) if header.get("spec_json") else {}
        self.summary = summary

    @property
    def columns(self) -> tuple:
        return self.rows.dtype.names

    def __getitem__(self, column: str):
        return self.rows[column]

    def __len__(self) -> int:
        return len(self.rows)

    def to_pandas(self):
        """The rows as a pandas DataFrame (needs pandas)."""
        return _pandas(self.rows)


def read_sweep(path) -> SweepResults:
    """Reads a sweep's results file (coni sweep -o); a torn last row is dropped, as coni does."""
    columns, rows, header = _coni._read_sweep(_os.fspath(path))
    return SweepResults(columns, rows, header)


def sweep(spec, results=None, *, jobs: int = 0, overrides=None, vehicle=None, shard=None, max_runs=None) -> SweepResults:
    """Runs a sweep as ``coni sweep SWEEP.yaml -o RESULTS.csv`` does, and reads its results.

    ``spec`` is the sweep spec's path, ``results`` the results file: the runs it already holds
    are skipped (run it again to resume); None keeps them in a temporary file, removed after
    reading. ``jobs`` threads (0: every CPU), ``overrides`` ({key: value}, --set),
    ``vehicle``, ``shard`` ("K/N") and ``max_runs`` are coni sweep's options. The GIL is
    released while it flies.
    """
    if results is None:
        import tempfile
        with tempfile.TemporaryDirectory(prefix="coni-sweep-") as folder:
            return sweep(spec, _os.path.join(folder, "results.csv"), jobs=jobs, overrides=overrides, vehicle=vehicle,
                         shard=shard, max_runs=max_runs)
    summary = _coni._sweep(_os.fspath(spec), _os.fspath(results), int(jobs), _override_texts(overrides),
                           _path(vehicle), shard, None if max_runs is None else int(max_runs))
    columns, rows, header = _coni._read_sweep(_os.fspath(results))
    return SweepResults(columns, rows, header, summary)
