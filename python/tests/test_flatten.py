"""flatten equals `multirig flatten` (the file it writes, read back), on OpenEXR's deep passes."""

import numpy as np
import pytest

import multirig
from conftest import DEEP_FILES, as_written, run_cli


@pytest.mark.parametrize("files", [DEEP_FILES[:1], DEEP_FILES], ids=["one", "passes"])
def test_flatten_equals_cli(files, tmp_path):
    out = tmp_path / "flat.exr"
    run_cli("flatten", *files, "-o", out)
    cli = multirig.read_flat(out)

    images = [multirig.read_deep(f) for f in files]
    flat = multirig.flatten(images if len(images) > 1 else images[0], threads=2)
    channels = multirig.flat_channels(images)
    # The file lists channels by name (EXR sorts them); the array in flatten's order.
    assert sorted(channels) == cli["channels"]
    order = [cli["channels"].index(c) for c in channels]
    types = [cli["channel_types"][i] for i in order]
    # The file's data window is the union of the inputs'; the array covers the same pixels.
    union = (min(i.data_window[0] for i in images), min(i.data_window[1] for i in images),
             max(i.data_window[2] for i in images), max(i.data_window[3] for i in images))
    assert cli["data_window"] == union
    assert flat.shape == cli["pixels"].shape and flat.dtype == np.float32
    # Exact once narrowed as the file narrows (half channels round to nearest even).
    np.testing.assert_array_equal(as_written(flat, types), cli["pixels"][..., order])


def test_flatten_does_not_depend_on_threads():
    images = [multirig.read_deep(f) for f in DEEP_FILES]
    np.testing.assert_array_equal(multirig.flatten(images, threads=1),
                                  multirig.flatten(images, threads=3))
