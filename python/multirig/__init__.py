"""multirig: seamless stereo compositing of deep OpenEXR renders from several stereo camera rigs.

The library behind the `multirig` command (design.md 10): shots, the parallax analysis, the
composite (to files, or to numpy arrays), the stereo QC, deep files as numpy views, flatten and the procedural
renderer. Bad input raises multirig.Error (a ValueError) with the CLI's one-line message; the
GIL is released during reading, compositing and writing.
"""

from ._multirig import (
    DeepImage,
    Error,
    MultirigWarning,
    Shot,
    __version__,
    analyze,
    composite,
    composite_frame_arrays,
    flat_channels,
    flatten,
    qc,
    read_deep,
    read_flat,
    render,
    set_openexr_threads,
)

__all__ = [
    "DeepImage",
    "Error",
    "MultirigWarning",
    "Shot",
    "__version__",
    "analyze",
    "composite",
    "composite_frame_arrays",
    "flat_channels",
    "flatten",
    "qc",
    "read_deep",
    "read_flat",
    "render",
    "set_openexr_threads",
]

# Shown as multirig.X (not multirig._multirig.X) in reprs and help().
for _name in ("DeepImage", "Shot"):
    globals()[_name].__module__ = __name__
del _name
