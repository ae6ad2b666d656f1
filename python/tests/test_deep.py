"""read_deep and DeepImage against `multirig inspect --json` and oiiotool, on OpenEXR's own deep
files; numpy views share the library's memory; from_arrays round-trips."""

import re
import subprocess

import numpy as np
import pytest

import multirig
from conftest import DEEP_FILES, inspect_json, which


@pytest.fixture(scope="module", params=DEEP_FILES, ids=lambda p: p.name)
def deep_file(request):
    return request.param


def test_read_deep_matches_inspect(deep_file):
    img = multirig.read_deep(deep_file)
    part = inspect_json(deep_file)["parts"][0]
    stats = part["deep_stats"]
    dw = part["data_window"]
    # inspect reports EXR's inclusive windows; DeepImage's are half-open.
    assert img.data_window == (dw["min"][0], dw["min"][1], dw["max"][0] + 1, dw["max"][1] + 1)
    assert img.shape == (dw["height"], dw["width"])
    assert img.channels == [c["name"] for c in part["channels"]]
    assert img.channel_types == {c["name"]: c["type"] for c in part["channels"]}
    assert img.view == part["view"]

    counts = img.counts
    assert counts.dtype == np.uint32 and counts.shape == img.shape
    assert img.total_samples == int(counts.sum(dtype=np.uint64)) == stats["total_samples"]
    assert int(counts.max()) == stats["max_samples_per_pixel"]
    hist = np.bincount(counts.ravel())
    assert {str(n): int(v) for n, v in enumerate(hist) if v} == stats[
        "samples_per_pixel_histogram"]
    z = img["Z"]
    assert [float(z.min()), float(z.max())] == stats["depth_range"]

    offsets = img.offsets
    assert offsets.dtype == np.uint64 and offsets.shape == (counts.size + 1,)
    assert offsets[0] == 0
    np.testing.assert_array_equal(np.diff(offsets), counts.ravel())
    for name in img.channels:
        assert img[name].shape == (img.total_samples,)
        assert img[name].dtype == np.float32
    assert img.report["samples_read"] == stats["total_samples"]


@pytest.mark.skipif(not which("oiiotool"), reason="oiiotool not installed")
def test_channel_sums_match_oiiotool(deep_file):
    # An oracle outside multirig: oiiotool's per-channel mean over all samples (printed with 6
    # decimals: the tolerance is the print's 5e-7 plus float summation, 2e-6 in all; Z's mean of
    # a few hundred is summed in float by oiiotool, so 1e-6 relative there).
    out = subprocess.run(["oiiotool", "--stats", str(deep_file)], capture_output=True,
                         text=True, check=True).stdout
    avg = [float(v) for v in re.search(r"Stats Avg: ([-0-9. ]+)", out).group(1).split()]
    img = multirig.read_deep(deep_file)
    ours = [float(img[c].astype(np.float64).mean()) for c in img.channels]
    # oiiotool lists R G B A Z (file order of its channel list), inspect sorts by name.
    order = sorted(range(len(img.channels)), key=lambda i: "RGBAZ".index(img.channels[i]))
    assert [ours[i] for i in order] == pytest.approx(avg, rel=1e-6, abs=2e-6)


def test_views_share_memory_and_are_read_only():
    img = multirig.read_deep(DEEP_FILES[0])
    r1, r2 = img["R"], img.samples("R")
    assert np.shares_memory(r1, r2)  # both views of the library's one buffer: no copy
    assert np.shares_memory(img.counts, img.counts)
    assert np.shares_memory(img.offsets, img.offsets)
    for a in (r1, img.counts, img.offsets):
        assert not a.flags.writeable
        with pytest.raises(ValueError):
            a[0] = 0
    # A view keeps the image alive after the last Python reference to it is gone.
    z = multirig.read_deep(DEEP_FILES[0])["Z"]
    assert np.isfinite(z).all() and z.size == img.total_samples


def test_from_arrays_round_trip():
    img = multirig.read_deep(DEEP_FILES[0])
    copy = multirig.DeepImage.from_arrays(
        img.counts, {c: img[c].astype(np.float16) if img.channel_types[c] == "half" else img[c]
                     for c in img.channels},
        origin=img.data_window[:2], display_window=img.display_window)
    assert copy.channel_types == img.channel_types
    assert copy.data_window == img.data_window
    np.testing.assert_array_equal(multirig.flatten(copy), multirig.flatten(img))


def test_from_arrays_sorts_pixels():
    # One pixel, two samples given back to front: flatten must see the front one first.
    counts = np.array([[2]], dtype=np.uint32)
    chans = {"R": np.array([0.5, 0.25], np.float32), "A": np.array([0.5, 0.5], np.float32),
             "Z": np.array([9.0, 1.0], np.float32)}
    img = multirig.DeepImage.from_arrays(counts, chans)
    np.testing.assert_array_equal(img["Z"], [1.0, 9.0])
    flat = multirig.flatten(img)
    assert multirig.flat_channels(img) == ["R", "A", "Z"]
    # front (R .25, A .5) over back (R .5, A .5): R = .25 + .5 * .5, A = .75, Z = 1.
    np.testing.assert_array_equal(flat[0, 0], np.array([0.5, 0.75, 1.0], np.float32))
