"""Type stub of the multirig package (the C++ extension multirig._multirig, re-exported).

Docstrings here are the runtime's (python/tests/test_package.py checks that they agree).
"""

import os
from typing import Any, Callable, Iterable, Literal, Mapping, Sequence, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

_Path = str | os.PathLike[str]
_Bounds = tuple[int, int, int, int]
_Engine = Literal["auto", "reference", "march", "quadtree", "splat"]

class Error(ValueError):
    """Bad input (a file, a shot value, an argument): a ValueError whose message is the CLI's
    one line without 'multirig: ', e.g. 'shot.json: rigs[1].interaxial: must be > 0'.
    Attributes: where (the file name or JSON path, may be empty), problem (what is wrong)."""

    where: str
    problem: str

class MultirigWarning(UserWarning):
    """What the CLI prints as 'multirig: warning: ...' (inconsistent blends allowed, samples
    the reader fixed, id channels dropped from flat output)."""

class DeepImage:
    """A deep image: per-pixel sample lists, as numpy views without a copy.

    Pixel (x, y) of the data window (half-open (x0, y0, x1, y1), absolute EXR pixel coordinates) owns
    samples offsets[p] .. offsets[p + 1] - 1 of every channel, p = (y - y0) * width + (x - x0);
    counts[y - y0, x - x0] is their number. Samples are sorted by (Z, ZBack) in each pixel; colour is
    premultiplied by A. Half channels are held (and viewed) as float32; channel_types says "half".
    Every array is read-only and keeps the image alive."""

    @staticmethod
    def from_arrays(
        counts: npt.NDArray[np.uint32],
        channels: Mapping[str, npt.NDArray[Any]],
        origin: tuple[int, int] = (0, 0),
        display_window: _Bounds | None = None,
    ) -> DeepImage:
        """Makes a deep image from numpy arrays (copied).

        counts: uint32 ndarray H x W, samples per pixel.
        channels: {name: ndarray of shape (counts.sum(),)}, in channel order: float32 (a float channel),
            float16 (a half channel, held as float) or uint32 (ids). Z, ZBack and A must be finite and
            ZBack >= Z; flatten needs Z and A.
        origin: (x0, y0) of the data window; display_window: (x0, y0, x1, y1), default the data window.
        Samples are stably sorted by (Z, ZBack) in each pixel.
        Raises multirig.Error naming the argument for a wrong type, dtype or shape."""
    @property
    def counts(self) -> npt.NDArray[np.uint32]:
        """uint32 ndarray H x W: samples per pixel of the data window."""
    @property
    def offsets(self) -> npt.NDArray[np.uint64]:
        """uint64 ndarray of H * W + 1 entries: pixel p's samples are offsets[p] .. offsets[p+1]-1."""
    def samples(self, name: str) -> npt.NDArray[np.float32] | npt.NDArray[np.uint32]:
        """The channel's samples, one per sample: float32 (half and float channels) or uint32."""
    def __getitem__(self, name: str) -> npt.NDArray[np.float32] | npt.NDArray[np.uint32]:
        """Same as samples(name)."""
    def __contains__(self, name: str) -> bool:
        """True when the image has the channel."""
    @property
    def channels(self) -> list[str]:
        """Channel names, in the file's order."""
    @property
    def channel_types(self) -> dict[str, Literal["half", "float", "uint"]]:
        """{name: 'half' | 'float' | 'uint'}: each channel's type in the file."""
    @property
    def data_window(self) -> _Bounds:
        """(x0, y0, x1, y1), half-open: the pixels the arrays cover."""
    @property
    def display_window(self) -> _Bounds:
        """(x0, y0, x1, y1), half-open: the image's frame."""
    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the data window."""
    @property
    def total_samples(self) -> int:
        """Samples in the image."""
    @property
    def path(self) -> str:
        """The file read ('' for an image made from arrays)."""
    @property
    def view(self) -> str:
        """The view read ('' when the file has no views)."""
    @property
    def report(self) -> dict[str, int]:
        """What the reader fixed: pixels_sorted, nan_z_dropped, alpha_clamped, zback_fixed, samples_read."""
    @property
    def warnings(self) -> list[str]:
        """The reader's warnings (also issued)."""

def read_deep(
    path: _Path, view: str | None = None, *, part: str | None = None, max_memory: int | str = "4G"
) -> DeepImage:
    """Reads a whole deep OpenEXR file (scanline or tiled, any part or view).

    view: "left", "right", ... for a multi-view file (None: the file's default view).
    part: a part name (None: the first deep part of the view).
    max_memory: cap on what the read may allocate, bytes or a str as the CLI's ("4G", "512M").
    The reader's fixes (NaN depths dropped, alpha clamped, unsorted pixels sorted) are counted in
    DeepImage.report and issued as MultirigWarning. Releases the GIL while reading.
    Raises multirig.Error with the CLI's message for a missing, damaged or non-deep file."""

def flatten(images: DeepImage | Sequence[DeepImage], *, threads: int = 0) -> npt.NDArray[np.float32]:
    """Merges deep images (render passes of one camera) and flattens them.

    Front-to-back "over" of each pixel's tidy samples (OpenEXR's merge, then the deep sample rules),
    exactly as `multirig flatten`. Returns a float32 ndarray H x W x C over the union of the images'
    data windows (row 0 is its top row); the channels are flat_channels(images): the colour channels,
    then A, then Z (front depth of the first sample with non-zero alpha, inf where there is none).
    Half channels are computed in float; the CLI writes them as half. Releases the GIL.

    images: a DeepImage or a list of them with the same display window.
    threads: 0 = the CPUs this process may use."""

def flat_channels(images: DeepImage | Sequence[DeepImage]) -> list[str]:
    """The channel names flatten(images) returns, in its order (colour channels, A, Z)."""

class FlatFile(TypedDict):
    pixels: npt.NDArray[np.float32]
    channels: list[str]
    channel_types: list[Literal["half", "float"]]
    data_window: _Bounds
    display_window: _Bounds

def read_flat(path: _Path, view: str | None = None) -> FlatFile:
    """Reads a flat EXR (a composite's output) whole, as float.

    Returns {"pixels": float32 ndarray H x W x C over the data window, "channels": [names],
    "channel_types": ["half" | "float", ...], "data_window": (x0, y0, x1, y1), "display_window":
    (x0, y0, x1, y1)} (half-open bounds).
    view: the part whose view attribute it is (a multi-view file), None for the first part."""

class Shot:
    """A shot (docs/shot-file.md): camera, rigs near to far with their renders, blends, engine, outputs.

    Parsed and checked when made, with the CLI's one-line messages (multirig.Error); input files are
    not opened until validate(), analyze() or composite() need them (a shot without a camera takes
    it from the first input's header)."""

    @staticmethod
    def load(path: _Path) -> Shot:
        """Reads a shot file. Relative paths in it are relative to its folder."""
    @staticmethod
    def from_dict(d: Mapping[str, Any], file: _Path = "<dict>") -> Shot:
        """A shot from a dict holding what a shot file holds.

        file: the name messages give the shot ("<dict>: rigs[1].interaxial: must be > 0"); relative
        paths in the dict are relative to its folder (the current folder for the default "<dict>").
        It is also recorded in the outputs' multirig:shot attribute."""
    def to_dict(self) -> dict[str, Any]:
        """The shot as a dict (a copy of what was loaded; paths as written there)."""
    def validate(self, frame: int | None = None, allow_inconsistent: bool = False) -> list[str]:
        """Checks the blends as composite() does before any pixel: ranges, order, and disparity
        consistency (p_m(start) < p_{m+1}(end)), reading `frame`'s first input (default 0) when the
        shot has no camera. Raises multirig.Error with the CLI's message; with allow_inconsistent an
        inconsistent blend is a MultirigWarning instead. Returns the warnings."""
    def at(self, frame: int) -> dict[str, Any]:
        """The camera and rigs of `frame` as multirig composites it: the shot's typed values,
        else its renders' headers (worldToCamera, worldToNDC, ...; docs/shot-file.md, "Cameras
        from the renders"), checked against each other (multirig.Error as the CLI's). A dict:
        {"frame", "camera": {width, height, focal_px, cx, cy, source}, "rigs": [{name,
        interaxial, hit_px, convergence, source}], "blends": [{start, end, ...}]}: the frame's
        values, its keys evaluated; the --stats entry's "rigs"."""
    def keys(self) -> dict[str, dict[str, Any]]:
        """The keyed values (docs/shot-file.md, "Keys"): {"blends[0].start": {"keys": [[frame,
        value], ...], "interp": "linear" | "step" | "smooth"}, ...}; {} for a still shot."""
    def set_keys(self, path: str, keys: float | Sequence[Sequence[float]],
                 interp: str = "linear") -> None:
        """Sets a keyable value: path "blends[M].start" (end, ratio, tension) or
        "rigs[K].interaxial" (convergence, hit_px); keys a number (the value, no keys) or a list of
        [frame, value] pairs. The shot is checked again as a shot file is (multirig.Error with the
        CLI's message, naming the key); on an error it is left as it was. to_dict() then holds the
        keys, to save with json.dump."""
    def values_at(self, frame: int) -> dict[str, Any]:
        """The shot's dict with every keyed value replaced by its value at `frame` (no render
        opened): what that frame's stamp records. at(frame) gives the resolved camera, rigs and
        blends, headers included."""
    @property
    def file(self) -> str:
        """The shot's file name (or from_dict's `file`)."""
    @property
    def has_frame_patterns(self) -> bool:
        """True when a file name holds a frame pattern (#### or %04d): composite() needs frames."""

def analyze(shot: Shot | _Path, *, svg: _Path | None = None) -> dict[str, Any]:
    """The composite's parallax in each blend, as `multirig analyze --json` prints it.

    shot: a Shot or a shot file name. svg: also write the SVG plot and top view of cast rays there.
    Returns a dict equal to the CLI's JSON: per blend the parallax table of the near rig, the far
    rig and the composite, monotone / reversals, slope jumps (C1), and the consistency figures.
    Inconsistent blends are MultirigWarnings, not errors (showing them is the point)."""

def composite(
    shot: Shot | _Path,
    frames: int | str | Iterable[int] | None = None,
    threads: int = 0,
    engine: _Engine | None = None,
    progress: Callable[[int, int, int], object] | None = None,
    *,
    allow_inconsistent: bool = False,
    max_memory: int | str = "4G",
    quadtree_depth: int = 7,
    skip_done: bool = False,
    ocio: _Path | None = None,
) -> list[dict[str, Any]]:
    """Composites frames of a shot to the files its output names, as `multirig composite`.

    The files are byte for byte the CLI's. Each frame is written under temporary names and renamed
    when complete; a failure leaves none of that frame's outputs behind. Every written frame of a
    shot from a file gets its stamp (<shot stem>.stamps/<frame>.json, what it was made from), as
    with the CLI.
    shot: a Shot or a shot file name.
    frames: None (a shot without frame patterns: its one frame), an int, a str as the CLI's
        --frames ("1001-1100", "1001", "1001-1100x5"), or a list of ints.
    threads: 0 = the CPUs this process may use (affinity mask, cgroup quota).
    engine: None = the shot's; or "auto", "reference", "march", "quadtree", "splat".
    progress: None, or a callable progress(frame, rows_done, rows_total) called after each block of
        rows (rows_done == rows_total when the frame is complete); an exception it raises stops the
        composite (so does Ctrl-C).
    Returns one dict per frame: the CLI's --stats entry (rays, early exits, engine figures, seconds,
    frame); with skip_done (the CLI's --skip-done), a frame whose stamp is current is not redone and
    its entry, from the stamp, says "skipped": True. Warnings are issued as MultirigWarning.
    ocio: the previews' OpenColorIO config (the CLI's --ocio); None: the shot's output.ocio config,
        else $OCIO, else multirig's sRGB curve.
    Releases the GIL while compositing; composites in several Python threads run at once."""

def qc(
    shot: Shot | _Path,
    frames: int | str | Iterable[int] | None = None,
    threads: int = 0,
    *,
    max_memory: int | str = "4G",
) -> dict[str, Any]:
    """The stereo QC of frames of a shot, as `multirig qc --json` (docs/qc.md); writes nothing.

    Each frame's figures come from its stamp when the stamp is current (written by composite), else
    from a composite that writes no file. shot, frames, threads: as composite().
    Returns {"limits", "within_limits", "frames_outside": [frame...], "parallax_pct": {"min", "max"},
    "frames": [{"frame", "from": "stamp" | "composite", "qc": {...}}]}; each "qc" is the --stats
    entry's "qc" (parallax_px / parallax_pct min, max, p001, p999, window_violations, content, ...).
    Releases the GIL while compositing."""

def composite_frame_arrays(
    shot: Shot | _Path,
    frame: int | None = None,
    *,
    threads: int = 0,
    engine: _Engine | None = None,
) -> dict[str, Any]:
    """Composites one frame of a shot in memory and returns its flat images; writes nothing.

    Returns {"left": ndarray, "right": ndarray, "channels": [names]}: float32 arrays H x W x C over
    the display window (row 0 is the top row), the channels of the shot's flat left / right outputs
    in the compositor's order (colour channels, A, Z, then parallax if the shot writes it; a file
    lists them sorted by name). The values are those `multirig composite` writes to its flat files,
    to the last bit: half channels are rounded to half as the file stores them (then held as
    float32). No stamp is written and the shot's outputs are not touched, so a script can hand a frame to numpy or
    OpenImageIO without files.
    shot: a Shot or a shot file name.
    frame: None (a shot without frame patterns: its one frame) or an int.
    threads: 0 = the CPUs this process may use (affinity mask, cgroup quota).
    engine: None = the shot's; or "auto", "reference", "march", "quadtree", "splat".
    Memory is the whole frame's flat rows (both eyes), not one block. Raises multirig.Error on bad
    input; warnings are issued as MultirigWarning. Releases the GIL while compositing; Ctrl-C stops
    it after the current block of rows."""

def set_openexr_threads(threads: int = 0) -> int:
    """Sizes OpenEXR's global thread pool (which its readers and writers use) as the CLI does.

    threads: 0 = the CPUs this process may use (affinity mask, cgroup quota). Returns the count set.
    The pool is process-wide state, so no other multirig call touches it: call this once at the top
    of a script that is the application (a farm task, a shot tool), not inside a host application
    that owns OpenEXR (Nuke, Houdini). Without it, files are compressed and decompressed on the
    calling task only: the outputs are the same bytes, but a composite is slower (README, Python)."""

class RenderedFile(TypedDict):
    name: str
    path: str
    samples: int
    seconds: float

def render(
    scene: str | os.PathLike[str] | Mapping[str, Any],
    rigs: _Path | Mapping[str, Any] | None = None,
    size: str | tuple[int, int] | None = None,
    spp: int = 8,
    seed: int = 0,
    out_dir: _Path = "multirig-render",
    *,
    multiview: bool = False,
    threads: int = 0,
) -> list[RenderedFile]:
    """Renders deep EXRs of a procedural scene from every camera of every rig, as `multirig render`.

    The files are byte for byte the CLI's: out_dir/<rig>.<eye>.exr (with multiview, out_dir/<rig>.exr
    holding views left and right), deep scanline, tidy, with the camera and rig as multirig:* header
    attributes; each written under a temporary name and renamed when complete.
    scene: a built-in scene ("castle", "lines", "fog"), a scene file, or a dict of one (docs/scenes.md).
    rigs: None (the built-in scene's), a rigs file, or a dict of one ({"camera": ..., "rigs": [...]}).
    size: None (the rigs' camera), "WxH" or (width, height): the camera scaled to keep the framing.
    spp: jittered rays per pixel; seed: the jitter's (same seed, same files).
    threads: 0 = the CPUs this process may use. Releases the GIL while rendering.
    Returns one dict per file written: name, path, samples, seconds."""
