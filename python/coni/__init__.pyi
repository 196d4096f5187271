# Type stubs of the package coni (python/coni/__init__.py; the C++ half in python/src/).
import os
from typing import Any, Iterable, Mapping, Sequence, Union

import numpy as np
import numpy.typing as npt

from ._coni import FLIGHT_LOG_COLUMNS as FLIGHT_LOG_COLUMNS
from ._coni import REFERENCE_COLUMNS as REFERENCE_COLUMNS
from ._coni import InputError as InputError
from ._coni import Reference as Reference
from ._coni import parse_reference as parse_reference
from ._coni import read_reference as read_reference

_Path = Union[str, os.PathLike[str]]
_Overrides = Union[Mapping[str, Any], Sequence[str], None]

__all__: list[str]
TIMING_METRICS: tuple[str, ...]
TIMING_LOG_COLUMNS: tuple[str, ...]

def author(spec: Union[_Path, Mapping[str, Any]], overrides: _Overrides = ..., *, accept_unconverged: bool = ...) -> Reference: ...

class CheckReport:
    limits: dict[str, dict[str, float]]
    violations: list[dict[str, Any]]
    inconsistency: dict[str, Any] | None
    scene: dict[str, Any] | None
    feasible: bool
    def __init__(self, report: dict[str, Any]) -> None: ...
    @property
    def passed(self) -> bool: ...

def check(
    reference: Union[Reference, _Path],
    limits: Mapping[str, float] | None = ...,
    scene: _Path | None = ...,
    *,
    vehicle: _Path | None = ...,
    margin_m: float | None = ...,
) -> CheckReport: ...

class FlightLog:
    rows: npt.NDArray[np.void]
    run: dict[str, Any] | None
    def __init__(self, rows: npt.NDArray[np.void], run_json: str) -> None: ...
    @property
    def columns(self) -> tuple[str, ...]: ...
    def __getitem__(self, column: str) -> npt.NDArray[np.float64]: ...
    def __len__(self) -> int: ...
    def to_pandas(self) -> Any: ...

def read_log(path: _Path) -> FlightLog: ...

class Flight:
    metrics: dict[str, Any]
    def __init__(self, run: Any, fail_above_m: float) -> None: ...
    @property
    def inputs(self) -> dict[str, Any]: ...
    @property
    def passed(self) -> bool: ...
    @property
    def log(self) -> FlightLog: ...
    def to_pandas(self) -> Any: ...
    def write_log(self, path: _Path) -> None: ...
    def playback(self, path: _Path, log_name: str = ...) -> None: ...

def fly(
    target: Union[Reference, _Path, Iterable[float]],
    *,
    motion: str | None = ...,
    v: float | None = ...,
    omega: float | None = ...,
    profile: str | None = ...,
    vehicle: _Path | None = ...,
    controller: str | None = ...,
    controller_config: _Path | None = ...,
    sim_config: _Path | None = ...,
    seed: int | None = ...,
    duration: float | None = ...,
    overrides: _Overrides = ...,
    force: bool = ...,
    fail_above: float = ...,
) -> Flight: ...

class OnboardController:
    def __init__(
        self,
        vehicle: _Path | None = ...,
        controller: str | None = ...,
        *,
        controller_config: _Path | None = ...,
        overrides: _Overrides = ...,
        command_delay_s: float = ...,
    ) -> None: ...
    @property
    def modelled_vehicle(self) -> str: ...
    @property
    def horizon(self) -> int: ...
    def add_imu(self, stamp_s: float, arrival_s: float, f_N_mps2: Iterable[float], rate_N_radps: Iterable[float]) -> None: ...
    def add_measurement(
        self, stamp_s: float, arrival_s: float, p_N_m: Iterable[float], v_N_mps: Iterable[float], q_NB: Iterable[float]
    ) -> None: ...
    def step(
        self,
        t_s: float,
        target: Union[Reference, Iterable[float]],
        p_N_m: Iterable[float],
        v_N_mps: Iterable[float],
        q_NB: Iterable[float],
        f_N_mps2: Iterable[float] = ...,
        rate_N_radps: Iterable[float] = ...,
        beta_N_radps2: Iterable[float] = ...,
    ) -> dict[str, Any]: ...

class SweepResults:
    rows: npt.NDArray[np.void]
    header: dict[str, Any]
    spec: dict[str, Any]
    summary: dict[str, Any] | None
    def __init__(self, columns: Sequence[str], rows: Sequence[Sequence[str]], header: dict[str, Any],
                 summary: dict[str, Any] | None = ...) -> None: ...
    @property
    def columns(self) -> tuple[str, ...]: ...
    def __getitem__(self, column: str) -> npt.NDArray[Any]: ...
    def __len__(self) -> int: ...
    def to_pandas(self) -> Any: ...

def read_sweep(path: _Path) -> SweepResults: ...
def sweep(
    spec: _Path,
    results: _Path | None = ...,
    *,
    jobs: int = ...,
    overrides: _Overrides = ...,
    vehicle: _Path | None = ...,
    shard: str | None = ...,
    max_runs: int | None = ...,
) -> SweepResults: ...
