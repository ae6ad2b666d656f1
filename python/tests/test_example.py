"""The example pipeline script runs and writes what it says."""

import os
import subprocess
import sys

from conftest import SOURCE

SCRIPT = SOURCE / "python" / "examples" / "pipeline.py"


def test_pipeline_example(castle_renders, tmp_path):
    out = tmp_path / "comp"
    p = subprocess.run([sys.executable, str(SCRIPT), str(castle_renders / "renders"), str(out),
                        "--frames", "1001-1002", "--threads", "2"],
                       capture_output=True, text=True, env=dict(os.environ), timeout=600)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0].startswith("blend fg -> bg [20.0, 60.0): parallax") and "monotone" in lines[0]
    table = [line.split() for line in lines if line.split() and line.split()[0].isdigit()]
    assert [row[0] for row in table] == ["1001", "1002"]
    assert all(row[1] == str(96 * 40 * 2) for row in table)  # rays: pixels x eyes
    for f in (1001, 1002):
        for name in (f"left.{f}.exr", f"right.{f}.exr", f"preview.{f}.sbs.png"):
            assert (out / name).exists(), name


def test_pipeline_example_reports_bad_input(tmp_path):
    p = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "none"), str(tmp_path)],
                       capture_output=True, text=True, env=dict(os.environ), timeout=600)
    assert p.returncode == 1
    assert p.stderr.strip() == f"pipeline: {tmp_path / 'none' / 'fg.left.exr'}: missing input " \
                               "(no such file)"
