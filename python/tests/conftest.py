"""Shared fixtures: the CLI (the oracle every test compares with), the real test data, and small
castle renders made once per pytest process."""

import contextlib
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess

import pytest

import multirig

SOURCE = pathlib.Path(os.environ.get("MULTIRIG_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
BUILD = pathlib.Path(os.environ.get("MULTIRIG_BUILD_DIR", SOURCE / "build"))
CLI = os.environ.get("MULTIRIG_CLI", str(BUILD / "multirig"))
DATA = pathlib.Path(os.environ.get("MULTIRIG_TEST_DATA", SOURCE / "tests" / "data"))
# A missing data file fails the run, naming it; it never skips the tests that need it.
for _needed in ("openexr-images/LowResLeftView/Balls.exr", "damaged"):
    if not (DATA / _needed).exists():
        raise FileNotFoundError(f"missing test data {DATA / _needed} (tests/data/README.md)")
DEEP_FILES = sorted((DATA / "openexr-images" / "LowResLeftView").glob("[BLT]*.exr"))
DAMAGED_FILES = sorted((DATA / "damaged").glob("*"))

# The castle renders of the tests: small (fast) but with every feature of the demo shot (two
# rigs, a bezier blend through the ground, semi-transparent objects in front).
CASTLE_SIZE = "96x40"
CASTLE_SPP = "2"


def run_cli(*args, check=True):
    """Runs `multirig ARGS`; returns the CompletedProcess (stdout, stderr as text)."""
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=600)
    if check and p.returncode != 0:
        raise AssertionError(f"multirig {' '.join(map(str, args))} failed: {p.stderr}")
    return p


def cli_error(*args):
    """The CLI's one-line message for bad input, without 'multirig: ' (asserts exit code 2)."""
    p = run_cli(*args, check=False)
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert lines and lines[-1].startswith("multirig: "), p.stderr
    return lines[-1][len("multirig: "):]


def demo_shot_dict():
    """The demo's main shot (src/app/demo.cpp: bezier / mix), without a camera: it comes from
    the renders' headers, as for a shot a studio writes by hand."""
    rigs = [
        {"name": "fg", "interaxial": 0.2, "convergence": 10.0,
         "left": "renders/fg.left.exr", "right": "renders/fg.right.exr"},
        {"name": "bg", "interaxial": 1.0, "convergence": 30.0,
         "left": "renders/bg.left.exr", "right": "renders/bg.right.exr"},
    ]
    return {
        "rigs": rigs,
        "blends": [{"start": 20.0, "end": 60.0, "shape": "bezier", "alpha": "mix"}],
        "output": {"left": "left.exr", "right": "right.exr", "preview": "preview"},
    }


@pytest.fixture(scope="session")
def castle_renders(tmp_path_factory):
    """A folder with renders/<rig>.<eye>.exr of the built-in castle (rendered by the CLI)."""
    d = tmp_path_factory.mktemp("castle")
    run_cli("render", "--scene", "castle", "-o", d / "renders", "--size", CASTLE_SIZE,
            "--spp", CASTLE_SPP)
    return d


@pytest.fixture
def castle(castle_renders, tmp_path):
    """A fresh folder holding the castle renders (linked) and shot.json: each test writes its
    own outputs."""
    (tmp_path / "renders").symlink_to(castle_renders / "renders")
    shot = tmp_path / "shot.json"
    shot.write_text(json.dumps(demo_shot_dict(), indent=2))
    return tmp_path


def exr_pixels_equal(a, b):
    """Pixels of two flat EXRs (multirig.read_flat dicts) are the same: same channels and
    windows, values equal bit for bit (NaN == NaN)."""
    import numpy as np

    assert a["channels"] == b["channels"]
    assert a["data_window"] == b["data_window"]
    np.testing.assert_array_equal(a["pixels"], b["pixels"])


def as_written(pixels, channel_types):
    """Float pixels as a file of these channel types holds them (half channels rounded to half,
    round to nearest even as OpenEXR's float -> half)."""
    import numpy as np

    out = pixels.copy()
    for c, t in enumerate(channel_types):
        if t == "half":
            out[..., c] = out[..., c].astype(np.float16).astype(np.float32)
    return out


def inspect_json(path):
    return json.loads(run_cli("inspect", "--json", path).stdout)


def which(tool):
    return shutil.which(tool)


@contextlib.contextmanager
def tune_server(*args, cwd=None, stop=signal.SIGTERM):
    """Runs `multirig tune ARGS` for the block: yields the URL it printed (its token in it) and
    the process; then stops it with `stop` (SIGINT is Ctrl-C) and asserts that it exits 0."""
    p = subprocess.Popen([CLI, "tune", *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline().strip()  # the URL line, or "" when it ended first
        m = re.fullmatch(r"multirig: tune: (http://127\.0\.0\.1:\d+/\?token=[0-9a-f]{32})", line)
        if not m:
            p.kill()
            raise AssertionError(f"multirig tune printed {line!r}: {p.communicate()[1]}")
        yield m.group(1), p
    finally:
        if p.poll() is None:
            p.send_signal(stop)
        err = p.communicate(timeout=60)[1]
    assert p.returncode == 0, err
    assert "multirig: tune: stopped" in err, err
