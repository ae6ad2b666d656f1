"""Each frame's camera and rigs from its renders' headers (docs/shot-file.md, "Cameras from the
renders"): Shot.at(frame) and composite() over frames whose renders carry different cameras,
against headers stamped by oiiotool with matrices computed here (OpenEXR's definitions: row
vectors, camera x right, y up, +z the view; NDC (0, 0) the display window's upper-left corner)."""

import json
import shutil
import subprocess

import numpy as np
import pytest

import multirig
from conftest import exr_pixels_equal, run_cli

W, H, F = 96, 40, 1920.0  # the castle renders' size; a lens float matrices hold exactly


def matrices(b, h, eye):
    """worldToCamera and worldToNDC of eye -1 / +1 of a rig (b, h) at the origin, unrotated."""
    w2c = np.eye(4)
    w2c[3, 0] = -eye * b / 2
    k = np.zeros((4, 4))
    k[0, 0], k[1, 1] = F / W, -F / H
    k[2, 0], k[2, 1], k[2, 3], k[3, 2] = (W / 2 + eye * h / 2) / W, (H / 2) / H, 1, 1
    return w2c, w2c @ k


def stamp(src, dst, b, h, eye):
    w2c, w2n = matrices(b, h, eye)
    csv = lambda m: ",".join(repr(float(v)) for v in m.reshape(16))
    subprocess.run(["oiiotool", str(src), "--eraseattrib", "multirig:.*", "--eraseattrib",
                    "worldToCamera", "--eraseattrib", "worldToNDC",
                    "--attrib:type=matrix", "worldToCamera", csv(w2c),
                    "--attrib:type=matrix", "worldToNDC", csv(w2n), "-o", str(dst)], check=True,
                   capture_output=True)


FRAMES = {1: (0.25, 48.0), 2: (0.375, 60.0)}  # fg's (interaxial, HIT) per frame; bg (1, 96)


@pytest.fixture
def sequence(castle_renders, tmp_path):
    if shutil.which("oiiotool") is None:
        pytest.fail("oiiotool is needed (scripts/install-deps.sh)")
    (tmp_path / "r").mkdir()
    for frame, fg in FRAMES.items():
        for rig, (b, h) in (("fg", fg), ("bg", (1.0, 96.0))):
            for eye, e in (("left", -1), ("right", 1)):
                stamp(castle_renders / "renders" / f"{rig}.{eye}.exr",
                      tmp_path / "r" / f"{rig}.{eye}.{frame:04d}.exr", b, h, e)
    shot = {"rigs": [{"name": n, "left": f"r/{n}.left.####.exr", "right": f"r/{n}.right.####.exr"}
                     for n in ("fg", "bg")],
            "blends": [{"start": 20.0, "end": 60.0}],
            "output": {"left": "comp/left.####.exr", "right": "comp/right.####.exr"}}
    (tmp_path / "seq.json").write_text(json.dumps(shot))
    return tmp_path


def test_at_gives_each_frames_rigs(sequence):
    shot = multirig.Shot.load(sequence / "seq.json")
    for frame, (b, h) in FRAMES.items():
        at = shot.at(frame)
        assert at["frame"] == frame
        assert at["camera"]["focal_px"] == F and at["camera"]["width"] == W
        fg, bg = at["rigs"]
        assert (fg["interaxial"], fg["hit_px"]) == (b, h)
        assert (bg["interaxial"], bg["hit_px"]) == (1.0, 96.0)
        assert fg["source"].startswith(f"worldToCamera of fg.left.{frame:04d}.exr")


def test_composite_range_equals_still_shots(sequence):
    entries = multirig.composite(sequence / "seq.json", frames=[1, 2], threads=2)
    assert [e["rigs"]["rigs"][0]["interaxial"] for e in entries] == [0.25, 0.375]
    for frame, (b, h) in FRAMES.items():
        still = {"camera": {"width": W, "height": H, "focal_px": F},
                 "rigs": [{"name": "fg", "interaxial": b, "hit_px": h,
                           "left": f"r/fg.left.{frame:04d}.exr", "right": f"r/fg.right.{frame:04d}.exr"},
                          {"name": "bg", "interaxial": 1.0, "hit_px": 96.0,
                           "left": f"r/bg.left.{frame:04d}.exr", "right": f"r/bg.right.{frame:04d}.exr"}],
                 "blends": [{"start": 20.0, "end": 60.0}],
                 "output": {"left": f"still/left.{frame}.exr", "right": f"still/right.{frame}.exr"}}
        (sequence / "still.json").write_text(json.dumps(still))
        run_cli("composite", sequence / "still.json")
        for eye in ("left", "right"):
            exr_pixels_equal(multirig.read_flat(sequence / "comp" / f"{eye}.{frame:04d}.exr"),
                             multirig.read_flat(sequence / "still" / f"{eye}.{frame}.exr"))


def test_a_typed_value_two_percent_off_is_refused(sequence):
    d = json.loads((sequence / "seq.json").read_text())
    d["rigs"][0].update({"interaxial": 0.25 * 1.02, "hit_px": 48.0})
    shot = multirig.Shot.from_dict(d, file=str(sequence / "typed.json"))
    with pytest.raises(multirig.Error) as e:
        shot.at(1)
    assert "rigs[0].interaxial: 0.255 but the renders of frame 1 say 0.25" in str(e.value)
