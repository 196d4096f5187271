"""docs/python.md's example runs as written (scripts/python-landing-figure runs its code block)
and draws its figure."""

import os
import pathlib
import shutil
import subprocess
import sys


def test_the_example_runs_and_draws_the_figure(tmp_path, source_dir):
    (tmp_path / "trajectories").mkdir()
    (tmp_path / "docs").mkdir()
    shutil.copy(source_dir / "trajectories" / "landing.yaml", tmp_path / "trajectories")
    result = subprocess.run([sys.executable, str(source_dir / "scripts" / "python-landing-figure"), str(tmp_path)],
                            capture_output=True, text=True, env=os.environ.copy())
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    # The three profiles flew the landing, each printing its outcome: landed.
    assert [line.split(":")[0] for line in lines[1:]] == ["ideal", "paper", "realistic"], result.stdout
    assert all(": landed at" in line for line in lines[1:]), result.stdout
    figure = tmp_path / "docs" / "python-landing.png"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The shipped figure is this example's: the same size of image.
    shipped = pathlib.Path(source_dir / "docs" / "python-landing.png").read_bytes()
    assert shipped[16:24] == figure.read_bytes()[16:24]  # the PNG header's width and height
