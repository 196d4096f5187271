"""author, read_reference, Reference and check: the same results as coni author and coni check."""

import json

import numpy as np
import pytest

import coni
from conftest import SHORT_LANDING, run_coni


def test_author_equals_coni_author(tmp_path, coni_bin, short_landing):
    """A spec given as a dict with the YAML's keys authors the file coni author writes from the
    YAML, byte for byte but the header line naming what it came from."""
    reference = coni.author(SHORT_LANDING)
    path = tmp_path / "py.csv"
    reference.write(path)
    py_lines = path.read_text().splitlines()
    cli_lines = short_landing.read_text().splitlines()
    spec_line = [i for i, line in enumerate(cli_lines) if line.startswith("# spec: ")]
    assert len(spec_line) == 1 and py_lines[spec_line[0]] == "# spec: spec"
    del py_lines[spec_line[0]], cli_lines[spec_line[0]]
    assert py_lines == cli_lines


def test_author_from_a_file_with_overrides(tmp_path, coni_bin, source_dir):
    """A path and overrides author exactly what coni author SPEC --set ... writes, bytes and all."""
    spec = source_dir / "trajectories" / "landing.yaml"
    cli = tmp_path / "cli.csv"
    run_coni(coni_bin, "author", spec, "--set", "start.position=[-2,0,1.5]", "-o", cli)
    reference = coni.author(spec, {"start.position": [-2, 0, 1.5]})
    assert reference.to_csv() == cli.read_text()
    assert reference.name == "landing" and not reference.periodic


def test_columns_view_the_samples(short_landing):
    """Each column is a read-only view of the C++ samples (no copy: it owns no data, its base
    keeps the Reference alive), equal to the file's column as numpy reads it."""
    reference = coni.read_reference(short_landing)
    lines = [line for line in short_landing.read_text().splitlines() if not line.startswith("#")]
    names = lines[0].split(",")
    values = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    table = {name: values[:, i] for i, name in enumerate(names)}
    assert names == coni.REFERENCE_COLUMNS and len(reference) == len(values) > 100
    for column in coni.REFERENCE_COLUMNS:
        view = reference[column]
        assert not view.flags.owndata and not view.flags.writeable
        np.testing.assert_array_equal(view, table[column], err_msg=column)
    px = reference["px"]
    del reference  # the view keeps the samples alive
    assert px[0] == table["px"][0]
    with pytest.raises(KeyError, match="no reference column 'p'"):
        coni.read_reference(short_landing)["p"]


def test_reference_round_trip(tmp_path, short_landing):
    """read_reference then write gives the same file; the metadata is the header's."""
    reference = coni.read_reference(short_landing)
    path = tmp_path / "again.csv"
    reference.write(path)
    assert path.read_bytes() == short_landing.read_bytes()
    assert reference.name == "short-landing" and reference.max_speed_mps == 1.2 and reference.sample_step_s == 0.01


def test_check_equals_coni_check(coni_bin, short_landing, source_dir):
    """Each limit's value, time and bound, the feasibility and the scene's passes are coni check --json's."""
    scene = source_dir / "trajectories" / "rings.yaml"
    cli = json.loads(run_coni(coni_bin, "check", short_landing, "--thrust-max", "12", "--scene", scene, "--json").stdout)
    report = coni.check(short_landing, limits={"thrust_max_mps2": 12.0}, scene=scene)
    for name, entry in report.limits.items():
        assert entry["value"] == cli[name] and entry["time_s"] == cli["time_s"][name], name
    for name, bound in cli["limits"].items():
        assert report.limits[name]["bound"] == (0.0 if bound is None else bound), name
    assert report.feasible == cli["feasible"]
    assert [(v["limit"], v["time_s"], v["value"], v["bound"]) for v in report.violations] == [
        (v["limit"], v["time_s"], v["value"], v["bound"]) for v in cli["violations"]]
    assert report.scene["passed"] == cli["scene_passed"]
    assert report.passed == (cli["feasible"] and cli["scene_passed"])


def test_check_a_feasible_reference(short_landing):
    """The reference coni author wrote passes against the limits it was authored under."""
    report = coni.check(coni.read_reference(short_landing))
    assert report.feasible and report.passed and report.violations == [] and report.inconsistency is None
    assert report.limits["max_speed_mps"]["value"] <= 1.2 + 1e-9


def test_check_errors(short_landing):
    """An unknown limit or a bound out of range is an InputError naming it."""
    with pytest.raises(coni.InputError, match="limits: unknown key 'speed'"):
        coni.check(short_landing, limits={"speed": 1.0})
    with pytest.raises(coni.InputError, match="thrust_max_mps2"):
        coni.check(short_landing, limits={"thrust_max_mps2": -1.0})
