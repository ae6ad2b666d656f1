"""Issue 35 from Python: composite() leaves no temporary under SIGTERM or two signals, an endless
frame iterable is bounded, a FIFO is refused without blocking, and values that are no JSON (a
numpy array, a lone surrogate) or hold control characters are multirig.Error."""

import itertools
import json
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import multirig
from conftest import demo_shot_dict, run_cli


def temporaries(folder):
    return [p for p in pathlib.Path(folder).rglob(".*") if ".tmp-" in p.name]


@pytest.fixture(scope="module")
def long_shot(tmp_path_factory):
    """Renders composited over many frames."""
    d = tmp_path_factory.mktemp("long")
    run_cli("render", "--scene", "castle", "-o", d / "renders", "--size", "960x402", "--spp", "1")
    shot = demo_shot_dict()
    shot["output"] = {"left": "comp/left.####.exr", "right": "comp/right.####.exr",
                      "preview": "comp/preview.####"}
    (d / "shot.json").write_text(json.dumps(shot))
    return d


def start_composite(folder):
    """A composite of many frames in another Python, once it writes (a temporary exists): the
    wait is for the work, not for a clock."""
    code = textwrap.dedent("""
        import sys, multirig
        multirig.composite(sys.argv[1], frames="1-100000", threads=1)
    """)
    p = subprocess.Popen([sys.executable, "-c", code, str(folder / "shot.json")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=folder)
    deadline = time.monotonic() + 120  # against a hang only
    while not [t for t in temporaries(folder) if f"-{p.pid}-" in t.name]:
        assert p.poll() is None, p.communicate()
        assert time.monotonic() < deadline, "no temporary appeared"
        time.sleep(0.002)
    return p


def send_together(p, signals):
    """All of `signals`, delivered before the process runs on: sent while it is stopped."""
    os.kill(p.pid, signal.SIGSTOP)
    os.waitid(os.P_PID, p.pid, os.WSTOPPED | os.WEXITED | os.WNOWAIT)
    for s in signals:
        p.send_signal(s)
    os.kill(p.pid, signal.SIGCONT)


@pytest.mark.parametrize("signals", [[signal.SIGTERM], [signal.SIGHUP],
                                     [signal.SIGINT, signal.SIGTERM]])
def test_composite_leaves_no_temporary_on_signals(long_shot, signals):
    p = start_composite(long_shot)
    send_together(p, signals)
    p.communicate(timeout=60)
    # SIGTERM and SIGHUP end Python by the signal itself, the temporaries removed first.
    assert p.returncode == -signals[-1], p.returncode
    assert temporaries(long_shot) == []


def test_an_endless_frame_iterable_is_bounded(long_shot):
    with pytest.raises(multirig.Error, match=r"composite: frames: more than 1000000 frames"):
        multirig.composite(long_shot / "shot.json", frames=itertools.count(1))


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "shot.json"
    os.mkfifo(fifo)
    with pytest.raises(multirig.Error, match=r"shot.json: not a regular file$"):
        multirig.Shot.load(fifo)


def test_values_that_are_no_json_are_multirig_errors():
    shot = demo_shot_dict()
    shot["rigs"][0]["interaxial"] = np.array([0.2])
    with pytest.raises(multirig.Error, match=r"rigs\[0\]\.interaxial: a ndarray is not JSON"):
        multirig.Shot.from_dict(shot)
    shot = demo_shot_dict()
    shot["rigs"][0]["left"] = "fg\ud800.exr"
    with pytest.raises(multirig.Error, match=r"rigs\[0\]\.left: holds a character that has no"):
        multirig.Shot.from_dict(shot)


def test_a_rig_name_with_a_control_character_is_refused():
    shot = demo_shot_dict()
    shot["rigs"][0]["name"] = "f\u0001g"
    with pytest.raises(multirig.Error, match=r"rigs\[0\]\.name: 'f\\x01g' holds a control"):
        multirig.Shot.from_dict(shot)


def test_seed_has_the_cli_rule(tmp_path):
    with pytest.raises(multirig.Error, match=r"render: seed"):
        multirig.render("castle", out_dir=tmp_path / "r", seed=-1)
    p = run_cli("render", "--scene", "castle", "-o", tmp_path / "r", "--seed", "-1", check=False)
    assert p.returncode == 2 and "--seed" in p.stderr, p.stderr
