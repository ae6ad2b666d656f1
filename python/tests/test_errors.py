"""Bad input through Python: multirig.Error (a ValueError) with the CLI's one-line message,
never a crash: wrong types, missing keys, damaged files, numpy arrays of the wrong dtype or
shape."""

import json
import math
import re

import numpy as np
import pytest

import multirig
from conftest import DAMAGED_FILES, DEEP_FILES, cli_error, demo_shot_dict, run_cli


def error_of(fn, *args, **kwargs):
    with pytest.raises(multirig.Error) as e:
        fn(*args, **kwargs)
    assert isinstance(e.value, ValueError)
    message = str(e.value)
    assert "\n" not in message and message
    assert message == (f"{e.value.where}: {e.value.problem}" if e.value.where else
                       e.value.problem)
    return message


@pytest.mark.parametrize("path", DAMAGED_FILES, ids=lambda p: p.name)
def test_damaged_file(path):
    p = run_cli("inspect", path, check=False)
    if p.returncode == 0:
        # Readable (this one lacks Z): read_deep reads any deep file, the CLI's flatten refuses
        # it when opening, Python's flatten when it needs the depth; both name the file.
        img = multirig.read_deep(path)
        assert cli_error("flatten", path, "-o", "/tmp/x.exr").startswith(f"{path}: no Z channel")
        assert error_of(multirig.flatten, img) == f"{path}: has no Z channel"
    else:
        assert error_of(multirig.read_deep, path) == cli_error("inspect", path)


def rows_and_sizes_blanked(message):
    # inspect reads blocks of 16 rows, read_deep the whole data window in one read: the message
    # is the same but for the rows (and bytes) of the read that failed.
    return re.sub(r"rows \d+-\d+", "rows _", re.sub(r"needs [\d.]+ \w+", "needs _", message))


def test_truncated_file(tmp_path):
    cut = tmp_path / "cut.exr"
    data = DEEP_FILES[0].read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    ours = error_of(multirig.read_deep, cut)
    assert "the file is truncated" in ours
    assert rows_and_sizes_blanked(ours) == rows_and_sizes_blanked(cli_error("inspect", cut))


def test_memory_cap():
    ours = error_of(multirig.read_deep, DEEP_FILES[0], max_memory="1K")
    assert "more than the --max-memory cap of 1.00 KiB" in ours
    assert rows_and_sizes_blanked(ours) == rows_and_sizes_blanked(
        cli_error("inspect", DEEP_FILES[0], "--max-memory", "1K"))


@pytest.mark.parametrize("call, message", [
    (lambda: multirig.read_deep(3), "read_deep: path: must be a file name (str or os.PathLike), "
                                    "not int"),
    (lambda: multirig.read_deep(DEEP_FILES[0], view=1), "read_deep: view: must be a str or None, "
                                                        "not int"),
    (lambda: multirig.read_deep(DEEP_FILES[0], view="right"), None),
    (lambda: multirig.read_deep(DEEP_FILES[0], max_memory=2.5), None),
    (lambda: multirig.flatten("Balls.exr"), "flatten: images: must be a DeepImage or a list of "
                                            "them (render passes), not str"),
    (lambda: multirig.flatten([]), "flatten: images: give at least one DeepImage"),
    (lambda: multirig.flatten([multirig.read_deep(DEEP_FILES[0]), None]),
     "flatten: images[1]: must be a DeepImage (read_deep), not NoneType"),
    (lambda: multirig.flatten(multirig.read_deep(DEEP_FILES[0]), threads=-1),
     "flatten: threads: must be in [0, 65536]"),
    (lambda: multirig.read_deep(DEEP_FILES[0])["Q"], None),
    (lambda: multirig.Shot.load(None), "Shot.load: path: must be a file name (str or "
                                       "os.PathLike), not NoneType"),
    (lambda: multirig.Shot.load("/no/such/shot.json"), "/no/such/shot.json: cannot open file"),
    (lambda: multirig.Shot.from_dict([1]), "Shot.from_dict: d: must be a dict (the shot file's "
                                           "JSON), not list"),
    (lambda: multirig.analyze(3), "analyze: shot: must be a multirig.Shot or a shot file name, "
                                  "not int"),
    (lambda: multirig.composite(3), "composite: shot: must be a multirig.Shot or a shot file "
                                    "name, not int"),
])
def test_wrong_arguments(call, message):
    got = error_of(call)
    if message:
        assert got == message


def composite_call(castle, **kwargs):
    return lambda: multirig.composite(str(castle / "shot.json"), **kwargs)


@pytest.mark.parametrize("kwargs, message", [
    ({"threads": "2"}, "composite: threads: must be an int, not str"),
    ({"threads": True}, "composite: threads: must be an int, not bool"),
    ({"engine": "fast"}, None),
    ({"engine": 1}, "composite: engine: must be a str, not int"),
    ({"frames": 2.5}, "composite: frames: must be an int, a str such as '1001-1100', or a list "
                      "of ints, not float"),
    ({"frames": "9-1"}, "composite: frames: frame range '9-1' ends before it starts"),
    ({"frames": []}, "composite: frames: give at least one frame"),
    ({"frames": [1, "2"]}, "composite: frames[1]: must be an int, not str"),
    ({"progress": 3}, "composite: progress: must be callable or None, not int"),
    ({"max_memory": "lots"}, None),
    ({"quadtree_depth": 40}, "composite: quadtree_depth: must be in [1, 30]"),
    ({"skip_done": None}, "composite: skip_done: must be a bool, not NoneType"),
    ({"allow_inconsistent": 1}, "composite: allow_inconsistent: must be a bool, not int"),
])
def test_wrong_composite_arguments(castle, kwargs, message):
    got = error_of(composite_call(castle, **kwargs))
    if message:
        assert got == message
    assert sorted(p.name for p in castle.iterdir()) == ["renders", "shot.json"]


def test_skip_done_needs_a_shot_file(castle):
    shot = multirig.Shot.from_dict(demo_shot_dict(), file=str(castle / "shot.json"))
    assert error_of(multirig.composite, shot, skip_done=True) == (
        "composite: skip_done: needs a shot from a file (Shot.load): frame stamps record the shot "
        "file")


def test_engine_message_is_the_clis(castle):
    cli = cli_error("composite", castle / "shot.json", "--engine", "fast")
    ours = error_of(composite_call(castle, engine="fast"))
    assert ours == cli.replace("--engine", "composite: engine")


def with_change(change):
    d = demo_shot_dict()
    change(d)
    return d


SHOT_CHANGES = {
    "no rigs": lambda d: d.pop("rigs"),
    "no interaxial": lambda d: d["rigs"][1].pop("interaxial"),
    "interaxial a str": lambda d: d["rigs"][0].update(interaxial="0.2"),
    "negative interaxial": lambda d: d["rigs"][0].update(interaxial=-1),
    "unknown key": lambda d: d.update(colour="red"),
    "rigs not a list": lambda d: d.update(rigs={"fg": 1}),
    "tension out of range": lambda d: d["blends"][0].update(tension=2),
    "bad shape": lambda d: d["blends"][0].update(shape="round"),
    "no outputs": lambda d: d.update(output={}),
    "left a number": lambda d: d["rigs"][0].update(left=5),
}


@pytest.mark.parametrize("name", SHOT_CHANGES)
def test_bad_shot_dict_has_the_clis_message(castle, name):
    # The same JSON in a file: the CLI's message names the file as from_dict's `file` does.
    d = with_change(SHOT_CHANGES[name])
    path = castle / "bad.json"
    path.write_text(json.dumps(d))
    cli = cli_error("analyze", path)

    def load_and_check():
        shot = multirig.Shot.from_dict(d, file=str(path))
        shot.validate()

    assert error_of(load_and_check) == cli
    assert error_of(lambda: multirig.Shot.load(path).validate()) == cli


@pytest.mark.parametrize("value, problem", [
    ({1, 2}, "a set is not JSON (dict, list, str, number, bool, None)"),
    (math.nan, "must be finite (JSON has no NaN or infinity)"),
    (10**30, "integer out of range"),
    (object(), "a object is not JSON (dict, list, str, number, bool, None)"),
])
def test_values_that_are_not_json(value, problem):
    d = demo_shot_dict()
    d["rigs"][0]["interaxial"] = value
    assert error_of(multirig.Shot.from_dict, d) == f"<dict>: rigs[0].interaxial: {problem}"


def test_non_str_key_and_self_nesting():
    d = demo_shot_dict()
    d["rigs"][0][1] = 2
    assert error_of(multirig.Shot.from_dict, d) == (
        "<dict>: rigs[0]: key 1 is not a str (JSON keys are strings)")
    loop = []
    loop.append(loop)
    d = demo_shot_dict()
    d["blends"] = loop
    assert "nested more than 64 levels deep" in error_of(multirig.Shot.from_dict, d)


def test_numpy_scalars_are_json():
    d = demo_shot_dict()
    d["rigs"][0]["interaxial"] = np.float32(0.25)
    d["blends"][0]["start"] = np.int64(20)
    assert multirig.Shot.from_dict(d).to_dict()["rigs"][0]["interaxial"] == 0.25


GOOD_COUNTS = np.array([[1, 2], [0, 1]], dtype=np.uint32)


def good_channels(n=4):
    return {"R": np.full(n, 0.5, np.float32), "A": np.full(n, 0.5, np.float32),
            "Z": np.arange(1, n + 1, dtype=np.float32)}


@pytest.mark.parametrize("counts, channels, kwargs, message", [
    ([[1, 2], [0, 1]], good_channels(), {},
     "counts: must be a numpy.ndarray (H x W, uint32), not list"),
    (GOOD_COUNTS.astype(np.int64), good_channels(), {}, "counts: dtype int64, expected uint32"),
    (GOOD_COUNTS.astype(np.float32), good_channels(), {},
     "counts: dtype float32, expected uint32"),
    (GOOD_COUNTS.ravel(), good_channels(), {}, "counts: must have 2 dimensions (H x W), not 1"),
    (GOOD_COUNTS, [("R", np.zeros(4, np.float32))], {},
     "channels: must be a dict {name: ndarray}, not list"),
    (GOOD_COUNTS, good_channels(3), {},
     "channels['R']: must have shape (4,), one value per sample (the sum of counts)"),
    (GOOD_COUNTS, {**good_channels(), "R": np.zeros((2, 2), np.float32)}, {},
     "channels['R']: must have shape (4,), one value per sample (the sum of counts)"),
    (GOOD_COUNTS, {**good_channels(), "R": np.zeros(4, np.float64)}, {},
     "channels['R']: dtype float64, expected float32, float16 or uint32 (ids)"),
    (GOOD_COUNTS, {**good_channels(), "R": [0.0] * 4}, {},
     "channels['R']: must be a numpy.ndarray (one value per sample), not list"),
    (GOOD_COUNTS, {**good_channels(), "Z": np.arange(4, dtype=np.uint32)}, {},
     "channels['Z']: must be float32 or float16 (it is a depth or alpha channel)"),
    (GOOD_COUNTS, {**good_channels(), "Z": np.array([1, np.nan, 2, 3], np.float32)}, {},
     "channels['Z']: sample 1 is not finite"),
    (GOOD_COUNTS, {**good_channels(), "ZBack": np.zeros(4, np.float32)}, {},
     "channels['ZBack']: sample 0 is before Z"),
    (GOOD_COUNTS, good_channels(), {"origin": (0,)}, "origin: must be a tuple of 2 ints, not tuple"),
    (GOOD_COUNTS, good_channels(), {"display_window": (0, 0, 0, 0)},
     "display_window: must be (x0, y0, x1, y1) with x0 < x1, y0 < y1"),
])
def test_bad_arrays(counts, channels, kwargs, message):
    got = error_of(multirig.DeepImage.from_arrays, counts, channels, **kwargs)
    assert got == "DeepImage.from_arrays: " + message


def test_flatten_needs_depth_and_alpha():
    img = multirig.DeepImage.from_arrays(GOOD_COUNTS, {"R": np.zeros(4, np.float32)})
    error_of(multirig.flatten, img)


def test_good_arrays_of_any_layout():
    # Non-contiguous views of the right dtype are accepted (copied).
    counts = np.zeros((2, 4), np.uint32)[:, ::2]
    counts[...] = 1
    big = np.arange(8, dtype=np.float32) + 1
    img = multirig.DeepImage.from_arrays(counts, {"A": big[::2] / 10, "Z": big[::2]})
    assert img.total_samples == 4 and img.shape == (2, 2)
