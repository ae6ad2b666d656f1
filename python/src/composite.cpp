// composite (frames to files, as `multirig composite`) and composite_frame_arrays (one frame to
// numpy, no file written).
#include <Imath/half.h>

#include <cstdlib>

#include "deep_image.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_sequence.h"
#include "multirig/pipeline/frame_stamp.h"
#include "multirig/pipeline/shot_qc.h"
#include "shot.h"

namespace multirig::python {

namespace {

// frames: None (the shot's only frame), an int, a str as the CLI's --frames, or ints.
std::vector<int> frames_arg(py::handle h, const Shot& shot, const std::string& where) {
    if (h.is_none()) {
        if (shot.has_frame_patterns())
            throw Error(shot.file, "file names hold a frame pattern: give frames (e.g. "
                                   "frames='1001-1100')");
        return {0};
    }
    if (py::isinstance<py::str>(h)) return parse_frame_range(h.cast<std::string>(), where);
    if (PyIndex_Check(h.ptr()) && !PyBool_Check(h.ptr()))
        return {int_arg(h, where, -(1 << 30), 1 << 30)};
    if (!py::hasattr(h, "__iter__"))
        throw Error(where, "must be an int, a str such as '1001-1100', or a list of ints, not " +
                               type_name(h));
    // Taken one at a time and bounded as the CLI's range, so that an endless iterable
    // (itertools.count()) is an Error, not a growing list; Ctrl-C is seen while collecting.
    std::vector<int> frames;
    for (py::handle f : py::iter(h)) {
        if (frames.size() % 1024 == 0 && PyErr_CheckSignals() < 0) throw py::error_already_set();
        if (frames.size() >= size_t(kMaxFrames))
            throw Error(where, "more than " + std::to_string(kMaxFrames) + " frames");
        frames.push_back(int_arg(f, where + "[" + std::to_string(frames.size()) + "]",
                                 -(1 << 30), 1 << 30));
    }
    if (frames.empty()) throw Error(where, "give at least one frame");
    return frames;
}

struct CompositeArgs {
    std::shared_ptr<PyShot> shot;
    FrameJobOptions job;
};

CompositeArgs composite_args(const std::string& fn, py::handle shot, py::handle threads,
                             py::handle engine, py::handle allow_inconsistent,
                             py::handle max_memory, py::handle quadtree_depth) {
    CompositeArgs a;
    a.shot = shot_arg(shot, fn + ": shot");
    a.job.threads = int_arg(threads, fn + ": threads", 0, 1 << 16);
    if (!engine.is_none())
        a.job.engine = parse_engine_kind(str_arg(engine, fn + ": engine"), fn + ": engine");
    a.job.allow_inconsistent = bool_arg(allow_inconsistent, fn + ": allow_inconsistent");
    a.job.max_memory = bytes_arg(max_memory, fn + ": max_memory");
    a.job.engine_options.quadtree_depth =
        int_arg(quadtree_depth, fn + ": quadtree_depth", 1, kQuadtreeDepthMax);
    return a;
}

// The frame's warnings as the CLI prints them (the reader's fixes last).
std::vector<std::string> frame_warnings(const FrameResult& r) {
    std::vector<std::string> w = r.warnings;
    if (r.read.any_fix()) w.push_back("frame " + std::to_string(r.frame) + ": " + r.read.to_string());
    return w;
}

// After each block of rows: the user's progress(frame, rows done, rows in all), and Ctrl-C.
// The callback holds a pointer, not a py::object: the frame job copies its options without the
// GIL, and copying a py::object would touch its reference count.
std::function<void(int, int)> block_callback(const py::object* progress, const int* frame) {
    return [progress, frame](int done, int total) {
        py::gil_scoped_acquire gil;
        if (!progress->is_none()) (*progress)(*frame, done, total);
        if (PyErr_CheckSignals() < 0) throw py::error_already_set();
    };
}

py::object composite(py::object shot, py::object frames_obj, py::object threads, py::object engine,
                   py::object progress_obj, py::object allow_inconsistent, py::object max_memory,
                   py::object quadtree_depth, py::object skip_done_obj, py::object ocio) {
    CompositeArgs a = composite_args("composite", shot, threads, engine, allow_inconsistent,
                                     max_memory, quadtree_depth);
    // As the CLI: the previews' display transform, once for the run (ocio=, output.ocio, $OCIO).
    a.job.display = std::make_shared<const DisplayTransform>(DisplayTransform::open(
        choose_display_settings(ocio.is_none() ? "" : path_arg(ocio, "composite: ocio"),
                                a.shot->shot.output.ocio, std::getenv("OCIO"))));
    const bool skip_done = bool_arg(skip_done_obj, "composite: skip_done");
    // As the CLI, every written frame gets its stamp (frame_stamp.h); a stamp records the shot
    // file, so a shot made from a dict has none.
    a.job.stamp = a.shot->from_file;
    if (skip_done && !a.shot->from_file)
        throw Error("composite: skip_done", "needs a shot from a file (Shot.load): frame stamps "
                                            "record the shot file");
    const py::object progress = callable_arg(progress_obj, "composite: progress");
    const std::vector<int> frames = frames_arg(frames_obj, a.shot->shot, "composite: frames");
    check_frame_range_files(a.shot->shot, frames);
    Shot s;
    {
        WithoutGil release;
        s = a.shot->with_camera(frames[0]);
    }
    int frame = frames[0];
    a.job.progress = block_callback(&progress, &frame);
    FrameSequenceEvents events;
    events.starting = [&](int f, size_t, size_t) { frame = f; };
    events.warn = [](const std::string& message) {
        py::gil_scoped_acquire gil;
        warn_all({message});
    };
    events.done = [](const FrameResult& r, size_t, size_t) {
        py::gil_scoped_acquire gil;
        warn_all(frame_warnings(r));
    };
    nlohmann::json entries;
    {
        WithoutGil release;
        entries = composite_frames(s, frames, a.job, skip_done, events);
    }
    return from_json(entries);
}

// multirig.qc: the stereo QC of frames (shot_qc.h), as `multirig qc --json` prints it.
py::object qc(py::object shot, py::object frames_obj, py::object threads, py::object max_memory) {
    CompositeArgs a =
        composite_args("qc", shot, threads, py::none(), py::bool_(false), max_memory, py::int_(7));
    const std::vector<int> frames = frames_arg(frames_obj, a.shot->shot, "qc: frames");
    const py::object no_progress = py::none();
    int frame = frames[0];
    a.job.progress = block_callback(&no_progress, &frame);
    ShotQc result;
    {
        WithoutGil release;
        const Shot s = a.shot->with_camera(frames[0]);
        result = shot_qc(s, frames, a.job, [&](int f, size_t, size_t) { frame = f; });
    }
    std::vector<std::string> warnings;
    for (const FrameQcEntry& f : result.frames)
        for (const std::string& w : f.warnings)
            warnings.push_back("frame " + std::to_string(f.frame) + ": " + w);
    warn_all(warnings);
    return from_json(result.to_json());
}

// A flat eye as the file holds it: Half channels narrowed to half (as the writer does) and widened
// back, so that the array equals the file's data to the last bit. Without the GIL (a whole frame).
void as_file_values(FlatImage& eye) {
    for (FlatChannel& c : eye.channels) {
        if (c.spec.type != SampleType::Half) continue;
        for (float& v : c.values) v = float(Imath::half(v));
    }
}

py::dict composite_frame_arrays(py::object shot, py::object frame_obj, py::object threads,
                                py::object engine) {
    CompositeArgs a = composite_args("composite_frame_arrays", shot, threads, engine,
                                     py::bool_(false), py::str("4G"), py::int_(7));
    const std::string where = "composite_frame_arrays: frame";
    if (!frame_obj.is_none() && (!PyIndex_Check(frame_obj.ptr()) || PyBool_Check(frame_obj.ptr())))
        throw Error(where, "must be an int or None, not " + type_name(frame_obj));
    const int frame = frames_arg(frame_obj, a.shot->shot, where)[0];
    const py::object no_progress = py::none();
    a.job.progress = block_callback(&no_progress, &frame);
    FrameImages images;
    {
        WithoutGil release;
        const Shot s = a.shot->with_camera(frame);
        images = composite_frame(s, frame, a.job);
        for (FlatImage& eye : images.eyes) as_file_values(eye);
    }
    warn_all(frame_warnings(images.result));
    py::dict d;
    d["channels"] = channel_names(images.eyes[0]);
    d["left"] = pixel_array(images.eyes[0]);
    d["right"] = pixel_array(images.eyes[1]);
    return d;
}

}  // namespace

void bind_composite(py::module_& m) {
    m.def("composite", &composite, py::arg("shot"), py::arg("frames") = py::none(),
          py::arg("threads") = 0, py::arg("engine") = py::none(), py::arg("progress") = py::none(),
          py::kw_only(), py::arg("allow_inconsistent") = false, py::arg("max_memory") = "4G",
          py::arg("quadtree_depth") = 7, py::arg("skip_done") = false, py::arg("ocio") = py::none(),
          R"(Composites frames of a shot to the files its output names, as `multirig composite`.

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
Releases the GIL while compositing; composites in several Python threads run at once.)");
    m.def(
        "qc", &qc, py::arg("shot"), py::arg("frames") = py::none(), py::arg("threads") = 0,
        py::kw_only(), py::arg("max_memory") = "4G",
        R"(The stereo QC of frames of a shot, as `multirig qc --json` (docs/qc.md); writes nothing.

Each frame's figures come from its stamp when the stamp is current (written by composite), else
from a composite that writes no file. shot, frames, threads: as composite().
Returns {"limits", "within_limits", "frames_outside": [frame...], "parallax_pct": {"min", "max"},
"frames": [{"frame", "from": "stamp" | "composite", "qc": {...}}]}; each "qc" is the --stats
entry's "qc" (parallax_px / parallax_pct min, max, p001, p999, window_violations, content, ...).
Releases the GIL while compositing.)");
    m.def("composite_frame_arrays", &composite_frame_arrays, py::arg("shot"),
          py::arg("frame") = py::none(), py::kw_only(), py::arg("threads") = 0,
          py::arg("engine") = py::none(),
          R"(Composites one frame of a shot in memory and returns its flat images; writes nothing.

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
it after the current block of rows.)");
}

}  // namespace multirig::python
