"""Keyed shot values from Python (docs/shot-file.md, "Keys"; docs/python.md): Shot.keys(),
Shot.set_keys() and Shot.values_at(), and composite() over a keyed shot, each frame against the
oracle of the still shot of that frame's values composited by the CLI."""

import json

import pytest

import multirig
from conftest import exr_pixels_equal, run_cli


@pytest.fixture(scope="module")
def move(tmp_path_factory):
    """The castle move's frames 1 and 25 at 128x54."""
    d = tmp_path_factory.mktemp("move")
    run_cli("render", "--scene", "castle", "--frames", "1-25x24", "--size", "128x54", "--spp", "1",
            "-o", d)
    return d


def test_keys_are_read_and_written(move):
    shot = multirig.Shot.load(move / "castle-move.shot.json")
    keys = shot.keys()
    assert keys["blends[0].start"] == {"keys": [[1, 20.0], [24, 18.5], [48, 16.0]],
                                       "interp": "smooth"}
    assert set(keys) == {"blends[0].start", "blends[0].end", "rigs[0].interaxial",
                         "rigs[0].convergence", "rigs[1].interaxial", "rigs[1].convergence"}
    shot.set_keys("blends[0].tension", [[1, 0.5], [25, 0.9]], interp="step")
    assert shot.keys()["blends[0].tension"] == {"keys": [[1, 0.5], [25, 0.9]], "interp": "step"}
    assert shot.to_dict()["blends"][0]["tension"] == {"keys": [[1, 0.5], [25, 0.9]],
                                                      "interp": "step"}
    assert shot.values_at(24)["blends"][0]["tension"] == 0.5
    assert shot.values_at(25)["blends"][0]["tension"] == 0.9
    assert shot.values_at(24)["blends"][0]["start"] == 18.5
    shot.set_keys("blends[0].tension", 0.7)
    assert "blends[0].tension" not in shot.keys()
    assert shot.values_at(25)["blends"][0]["tension"] == 0.7


def test_bad_keys_are_the_cli_messages_and_leave_the_shot(move):
    shot = multirig.Shot.load(move / "castle-move.shot.json")
    with pytest.raises(multirig.Error, match=r"blends\[0\]\.start\.keys\[1\]: frame 1 is not "
                                             r"after the previous key's 5"):
        shot.set_keys("blends[0].start", [[5, 20], [1, 21]])
    assert shot.keys()["blends[0].start"]["keys"][0] == [1, 20.0]
    with pytest.raises(multirig.Error, match=r"'blends\[0\]\.shape' is not a keyable value"):
        shot.set_keys("blends[0].shape", [[1, 2]])
    with pytest.raises(multirig.Error, match=r"'blends\[3\]\.start': the shot has 1 blends"):
        shot.set_keys("blends[3].start", [[1, 2]])


def test_each_frame_is_the_still_shot_of_its_values(move):
    shot = multirig.Shot.load(move / "castle-move.shot.json")
    shot.set_keys("blends[0].ratio", [[1, 1.0], [25, 2.0]], interp="linear")
    (move / "keyed.json").write_text(json.dumps(shot.to_dict()))
    entries = multirig.composite(move / "keyed.json", frames=[1, 25], threads=2)
    assert [e["blends"][0]["ratio"] for e in entries] == [1.0, 2.0]
    assert [e["rigs"]["blends"][0]["start"] for e in entries] == [20.0, shot.values_at(25)["blends"][0]["start"]]
    for frame in (1, 25):
        still = shot.values_at(frame)
        still["output"] = {"left": f"still/left.{frame}.exr", "right": f"still/right.{frame}.exr",
                           "floating_window": still["output"]["floating_window"]}
        (move / "still.json").write_text(json.dumps(still))
        run_cli("composite", move / "still.json", "--frames", frame)
        for eye in ("left", "right"):
            exr_pixels_equal(multirig.read_flat(move / "out" / f"move.{eye}.{frame:04d}.exr"),
                             multirig.read_flat(move / "still" / f"{eye}.{frame}.exr"))
    assert multirig.Shot.load(move / "keyed.json").at(25)["blends"][0]["ratio"] == 2.0
