"""The tests' shared inputs: the coni binary and the source tree (from ctest's environment),
and a short landing authored once for the session."""

import os
import pathlib
import subprocess

import pytest


def _required(name: str) -> str:
    value = os.environ.get(name)
    if not value:
        pytest.exit(f"{name} is not set: run these tests through ctest (ctest -L python)", returncode=2)
    return value


@pytest.fixture(scope="session")
def coni_bin() -> str:
    return _required("CONI_BIN")


@pytest.fixture(scope="session")
def source_dir() -> pathlib.Path:
    return pathlib.Path(_required("CONI_SOURCE_DIR"))


def run_coni(coni_bin: str, *arguments, check: bool = True) -> subprocess.CompletedProcess:
    result = subprocess.run([coni_bin, *map(str, arguments)], capture_output=True, text=True)
    if check and result.returncode not in (0, 1):  # 1: a flight that failed its judgement still wrote its outputs
        raise AssertionError(f"coni {' '.join(map(str, arguments))}: exit {result.returncode}: {result.stderr}")
    return result


# A short landing (1.5 m down from 1 m behind the pad), so that each flight of it takes well
# under a second: authored once by coni author, the file every fixed-plan test flies.
SHORT_LANDING = {
    "name": "short-landing",
    "start": {"position": [-1.0, 0.0, 1.5]},
    "goal": {"position": [0.0, 0.0, 0.0]},
    "waypoints": [[0.0, 0.0, 0.3]],
    "time": {"mode": "optimise", "rho": 20},
    "limits": {"max_speed_mps": 1.2, "max_accel_mps2": 1.5, "max_vertical_speed_mps": 0.6},
}


@pytest.fixture(scope="session")
def short_landing(tmp_path_factory, coni_bin) -> pathlib.Path:
    folder = tmp_path_factory.mktemp("landing")
    spec = folder / "short-landing.yaml"
    spec.write_text(
        "name: short-landing\n"
        "start:\n  position: [-1.0, 0.0, 1.5]\n"
        "goal:\n  position: [0.0, 0.0, 0.0]\n"
        "waypoints:\n  - [0.0, 0.0, 0.3]\n"
        "time:\n  mode: optimise\n  rho: 20\n"
        "limits:\n  max_speed_mps: 1.2\n  max_accel_mps2: 1.5\n  max_vertical_speed_mps: 0.6\n"
    )
    reference = folder / "short-landing.csv"
    run_coni(coni_bin, "author", spec, "-o", reference)
    return reference
