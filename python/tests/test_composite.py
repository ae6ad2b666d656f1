"""composite() writes the CLI's files byte for byte and the same statistics; progress; two
Python threads compositing at once."""

import json
import shutil
import threading
import time

import numpy as np
import pytest

import multirig
from multirig import _multirig
from conftest import demo_shot_dict, run_cli

OUTPUTS = ["left.exr", "right.exr", "preview.sbs.png", "preview.anaglyph.png"]
# The --stats figures that are counts (exact for any thread count); times are not compared.
COUNTS = ["rays", "rays_opaque_before_blend", "rays_blend_empty", "early_exits",
          "samples_composited", "engine", "quadtree"]


def cli_composite(castle, *args):
    """Runs the CLI on castle/shot.json; returns its outputs' bytes and its --stats."""
    shot = castle / "shot.json"
    run_cli("composite", shot, "--stats", castle / "stats.json", *args)
    files = {name: (castle / name).read_bytes() for name in OUTPUTS}
    for name in OUTPUTS:
        (castle / name).unlink()
    return files, json.loads((castle / "stats.json").read_text())


def counts(stats):
    return [{k: s[k] for k in COUNTS} for s in stats]


@pytest.mark.parametrize("engine", [None, "quadtree"])
def test_files_byte_identical_to_cli(castle, engine):
    cli_files, cli_stats = cli_composite(castle, *(["--engine", engine] if engine else []))
    # The same shot file name: the outputs record it (multirig:shot), as every other attribute.
    stats = multirig.composite(multirig.Shot.load(str(castle / "shot.json")), engine=engine,
                               threads=2)
    for name in OUTPUTS:
        assert (castle / name).read_bytes() == cli_files[name], name
    assert counts(stats) == counts(cli_stats)
    assert [s["frame"] for s in stats] == [0]
    assert stats[0]["threads"] == 2


def test_frames_and_progress(castle):
    d = demo_shot_dict()
    d["output"] = {"left": "out/left.####.exr", "right": "out/right.%04d.exr"}
    shot = multirig.Shot.from_dict(d, file=str(castle / "frames.json"))
    with pytest.raises(multirig.Error, match="frame pattern: give frames"):
        multirig.composite(shot)
    calls = []
    stats = multirig.composite(shot, frames="7-9x2", progress=lambda *a: calls.append(a))
    assert [s["frame"] for s in stats] == [7, 9]
    for f in (7, 9):
        assert (castle / "out" / f"left.{f:04d}.exr").exists()
        assert (castle / "out" / f"right.{f:04d}.exr").exists()
    height = 40
    assert calls[-1] == (9, height, height)
    assert [c for c in calls if c[1] == c[2]] == [(7, height, height), (9, height, height)]
    assert multirig.composite(shot, frames=[3])[0]["frame"] == 3
    # Fixed output names over several frames: each frame would replace the one before.
    d["output"] = {"left": "out/left.exr", "right": "out/right.####.exr"}
    fixed = multirig.Shot.from_dict(d, file=str(castle / "fixed.json"))
    with pytest.raises(multirig.Error, match=r"output.left: .* has no frame pattern .* each of "
                                             r"the 2 frames would replace the one before"):
        multirig.composite(fixed, frames="7-8")
    assert not (castle / "out" / "left.exr").exists()


def test_progress_exception_stops_and_leaves_nothing(castle):
    def stop(frame, done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        multirig.composite(str(castle / "shot.json"), progress=stop)
    # No output, and no temporary file left behind.
    assert sorted(p.name for p in castle.iterdir()) == ["renders", "shot.json"]


def test_two_threads_at_once(castle):
    # Two shots of the same renders composited by two Python threads at the same time (the GIL
    # is released, so they overlap); each must write the files a lone run writes.
    cli_files, _ = cli_composite(castle)
    for k in range(2):
        d = demo_shot_dict()
        d["output"] = {name.split(".")[0]: f"t{k}/{name.split('.')[0]}" +
                       (".exr" if name.endswith(".exr") else "")
                       for name in ["left.exr", "right.exr", "preview"]}
        (castle / f"shot{k}.json").write_text(json.dumps(d))
    overlap = threading.Barrier(2)
    errors = []

    def run(k):
        try:
            # Both wait after their first block of rows: the frames are in flight together.
            multirig.composite(str(castle / f"shot{k}.json"), threads=1,
                               progress=lambda f, done, total: done < total and overlap.wait(60))
        except BaseException as e:  # reported below, in the main thread
            errors.append(e)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for k in range(2):
        # Only multirig:shot differs from the CLI's run: compare pixels and the shot attribute.
        for eye in ("left", "right"):
            ours = multirig.read_flat(castle / f"t{k}" / f"{eye}.exr")
            theirs_path = castle / f"cli.{eye}.exr"
            theirs_path.write_bytes(cli_files[f"{eye}.exr"])
            theirs = multirig.read_flat(theirs_path)
            assert ours["channels"] == theirs["channels"]
            np.testing.assert_array_equal(ours["pixels"], theirs["pixels"])
        assert ((castle / f"t{k}" / "preview.sbs.png").read_bytes() ==
                cli_files["preview.sbs.png"])


def stretches_without_the_gil(call, timeout=60.0):
    """(stretches, stretches that kept the GIL) of `call`. Each stretch of library work that
    releases the GIL (WithoutGil, python/src/bindings.h) waits at its end until another Python
    thread has ticked since it began; the ticker can only tick while the GIL is free, so a stretch
    that kept it sees no tick and times out. The verdict needs no clock: the timeout is only for a
    stretch that keeps the GIL, and generous."""
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            _multirig._gil_probe_tick()
            time.sleep(0.001)

    _multirig._gil_probe_arm(timeout)
    t = threading.Thread(target=ticker)
    t.start()
    try:
        call()
    finally:
        stop.set()
        t.join()
        result = _multirig._gil_probe_result()  # disarmed even when the call raised
    return result


def assert_released_the_gil(call):
    stretches, kept = stretches_without_the_gil(call)
    assert stretches >= 1 and kept == 0, (stretches, kept)


def test_the_gil_probe_sees_a_call_that_keeps_the_gil():
    # The probe's negative control: a stretch that holds the GIL throughout gets no tick.
    assert stretches_without_the_gil(_multirig._gil_probe_hold, timeout=0.2) == (1, 1)


def test_gil_released_while_compositing_reading_flattening(castle):
    from conftest import DEEP_FILES

    shot = multirig.Shot.load(castle / "shot.json")
    assert_released_the_gil(lambda: multirig.composite(shot, threads=1))
    images = []
    assert_released_the_gil(lambda: images.extend(multirig.read_deep(DEEP_FILES[1])
                                                  for _ in range(3)))
    assert_released_the_gil(lambda: multirig.flatten(images, threads=1))


def test_stamps_and_skip_done(castle):
    shot = multirig.Shot.load(str(castle / "shot.json"))
    first = multirig.composite(shot)
    assert (castle / "shot.stamps" / "0000.json").exists()
    mtime = (castle / "left.exr").stat().st_mtime_ns
    again = multirig.composite(shot, skip_done=True)
    assert again[0]["skipped"] is True and counts(again) == counts(first)
    assert (castle / "left.exr").stat().st_mtime_ns == mtime
    # The CLI takes the stamp Python wrote as its own.
    p = run_cli("composite", castle / "shot.json", "--skip-done")
    assert "skipped" in p.stderr
    assert (castle / "left.exr").stat().st_mtime_ns == mtime


@pytest.mark.parametrize("engine", [None, "splat"])
def test_frame_arrays_equal_cli_files(castle, engine):
    cli_composite(castle, *(["--engine", engine] if engine else []))
    before = sorted(p.name for p in castle.iterdir())
    arrays = multirig.composite_frame_arrays(str(castle / "shot.json"), engine=engine, threads=2)
    assert sorted(p.name for p in castle.iterdir()) == before, "composite_frame_arrays wrote"
    # The CLI's files were removed by cli_composite: write them again to compare with.
    run_cli("composite", castle / "shot.json", *(["--engine", engine] if engine else []))
    for eye in ("left", "right"):
        flat = multirig.read_flat(castle / f"{eye}.exr")
        assert sorted(arrays["channels"]) == flat["channels"]  # a file sorts them by name
        assert arrays["channels"][-2:] == ["A", "Z"]
        assert flat["data_window"] == flat["display_window"]
        assert arrays[eye].dtype == np.float32
        in_file_order = arrays[eye][..., [arrays["channels"].index(c) for c in flat["channels"]]]
        assert in_file_order.shape == flat["pixels"].shape
        # Bit for bit: compare the float data as integers (NaN and -0 included).
        assert np.array_equal(in_file_order.view(np.uint32), flat["pixels"].view(np.uint32)), eye
    assert set(arrays) == {"left", "right", "channels"}


def test_frame_arrays_bad_input(castle):
    with pytest.raises(multirig.Error, match="composite_frame_arrays: frame: must be an int"):
        multirig.composite_frame_arrays(str(castle / "shot.json"), frame="1")
    with pytest.raises(multirig.Error, match="composite_frame_arrays: threads"):
        multirig.composite_frame_arrays(str(castle / "shot.json"), threads=-1)
    with pytest.raises(multirig.Error, match="no-such.json"):
        multirig.composite_frame_arrays(str(castle / "no-such.json"))
    d = demo_shot_dict()
    d["output"] = {"left": "out/left.####.exr", "right": "out/right.####.exr"}
    with pytest.raises(multirig.Error, match="frame pattern: give frames"):
        multirig.composite_frame_arrays(multirig.Shot.from_dict(d, file=str(castle / "f.json")))


def test_frame_arrays_release_the_gil(castle):
    shot = multirig.Shot.load(castle / "shot.json")
    assert_released_the_gil(lambda: multirig.composite_frame_arrays(shot, threads=1))


def test_ocio_previews_are_the_clis(castle):
    from conftest import DATA

    config = DATA / "ocio" / "config.ocio"
    run_cli("composite", castle / "shot.json", "--ocio", config)
    cli = {n: (castle / n).read_bytes() for n in OUTPUTS}
    multirig.composite(str(castle / "shot.json"), ocio=config)
    for name in OUTPUTS:
        assert (castle / name).read_bytes() == cli[name], name
    assert b"OpenColorIO display 'monitor', view 'gamma22'" in cli["preview.sbs.png"]
    with pytest.raises(multirig.Error, match="no such OpenColorIO config"):
        multirig.composite(str(castle / "shot.json"), ocio=castle / "none.ocio")
