// Shot (load, from_dict, to_dict, validate) and analyze.
#include "shot.h"

#include "multirig/app/analysis_report.h"
#include "multirig/base/error.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/base/json.h"
#include "multirig/pipeline/shot_keys.h"

namespace multirig::python {

Shot PyShot::with_camera(int frame) const {
    Shot s = shot;
    resolve_camera(s, frame);
    return s;
}

std::shared_ptr<PyShot> shot_arg(py::handle h, const std::string& where) {
    if (py::isinstance<PyShot>(h)) return h.cast<std::shared_ptr<PyShot>>();
    if (py::isinstance<py::str>(h) || py::hasattr(h, "__fspath__"))
        return PyShot::load(path_arg(h, where));
    throw Error(where, "must be a multirig.Shot or a shot file name, not " + type_name(h));
}

std::shared_ptr<PyShot> PyShot::load(const std::string& path) {
    auto s = std::make_shared<PyShot>();
    s->source = load_json_file(path);
    s->shot = parse_shot(s->source, path);
    s->from_file = true;
    return s;
}

namespace {

std::shared_ptr<PyShot> from_dict(py::object d, py::object file_obj) {
    auto s = std::make_shared<PyShot>();
    const std::string file = path_arg(file_obj, "Shot.from_dict: file");
    if (!py::isinstance<py::dict>(d))
        throw Error("Shot.from_dict: d", "must be a dict (the shot file's JSON), not " +
                                             type_name(d));
    s->source = to_json(d, file + ":");
    s->shot = parse_shot(s->source, file);
    return s;
}

int frame_arg(py::handle h, const std::string& where) {
    return h.is_none() ? 0 : int_arg(h, where, -(1 << 30), 1 << 30);
}

py::list validate(const PyShot& self, py::object frame, py::object allow_inconsistent) {
    const std::string where = "Shot.validate";
    const int f = frame_arg(frame, where + ": frame");
    const bool allow = bool_arg(allow_inconsistent, where + ": allow_inconsistent");
    std::vector<std::string> warnings;
    {
        WithoutGil release;
        const Shot s = self.with_camera(f);
        // The compositor's own check, with its message ("<shot>: blends[0]: ...").
        warnings = validate_blends(*s.camera, s.rig_list(), s.blends,
                                   allow, s.file + ":");
    }
    warn_all(warnings);
    py::list out;
    for (const auto& w : warnings) out.append(w);
    return out;
}

py::object analyze(py::object shot_obj, py::object svg_obj) {
    const auto self = shot_arg(shot_obj, "analyze: shot");
    const std::string svg = svg_obj.is_none() ? "" : path_arg(svg_obj, "analyze: svg");
    nlohmann::json j;
    std::vector<std::string> warnings;
    {
        WithoutGil release;
        // As `multirig analyze`: frame 0's headers give a missing camera; inconsistent blends are
        // reported (warnings), not refused, since showing them is what analyze is for.
        const Shot s = self->with_camera(0);
        if (!svg.empty()) check_side_output(s, 0, svg, {".svg"}, "analyze: svg");
        const std::vector<Rig> rigs = s.rig_list();
        warnings = validate_blends(*s.camera, rigs, s.blends, true, s.file + ":");
        const ShotAnalysis an = analyze_shot(*s.camera, rigs, s.blends);
        j = analysis_json(an);
        if (!svg.empty()) write_text_file(svg, analysis_svg(an));
    }
    warn_all(warnings);
    return from_json(j);
}

// The frame's camera and rigs (frame_rigs.h), as --stats and the stamp hold them.
py::object at(const PyShot& self, py::object frame) {
    const int f = frame_arg(frame, "Shot.at: frame");
    nlohmann::json j;
    {
        WithoutGil release;
        const FrameRigs fr = resolve_frame_rigs(self.shot, f);
        j = fr.to_json();
        for (const auto& w : fr.warnings) j["warnings"].push_back(w);
    }
    return from_json(j);
}

// "blends[M].NAME" or "rigs[K].NAME" of a keyable value: (list, index, name), else Error.
std::tuple<std::string, size_t, std::string> value_path(const std::string& path,
                                                        const PyShot& self,
                                                        const std::string& where) {
    for (const auto& [list, names] :
         {std::pair{std::string("blends"), keyable_blend_values()},
          std::pair{std::string("rigs"), keyable_rig_values()}}) {
        const std::string head = list + "[";
        if (path.rfind(head, 0) != 0) continue;
        const size_t close = path.find("].", head.size());
        const std::string digits = path.substr(head.size(), close - head.size());
        if (close == std::string::npos || digits.empty() ||
            digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 6)
            break;
        const size_t index = std::stoul(digits);
        const std::string name = path.substr(close + 2);
        const size_t count = self.source.at(list).size();
        if (index >= count)
            throw Error(where, "'" + path + "': the shot has " + std::to_string(count) + " " +
                                   list);
        for (const char* n : names)
            if (name == n) return {list, index, name};
        break;
    }
    throw Error(where, "'" + path + "' is not a keyable value (blends[M].start, end, ratio, "
                       "tension; rigs[K].interaxial, convergence, hit_px)");
}

// The keyed values, {"blends[0].start": {"keys": [[frame, value], ...], "interp": ...}}.
py::dict keys_of(const PyShot& self) {
    py::dict out;
    for (const ShotKey& k : self.shot.keys) out[py::str(k.path())] = from_json(key_curve_json(k.curve));
    return out;
}

// Sets one value: a number (no keys) or keys [(frame, value), ...] with `interp`. The shot is
// parsed again as a file would be (the same messages); on an error it is left as it was.
void set_keys(PyShot& self, const std::string& path, py::object value, const std::string& interp) {
    const std::string where = "Shot.set_keys";
    const auto [list, index, name] = value_path(path, self, where + ": path");
    nlohmann::json source = self.source;
    nlohmann::json& v = source[list][index][name];
    if (py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value))
        v = value.cast<double>();
    else
        v = {{"keys", to_json(value, where + ": keys")}, {"interp", interp}};
    self.shot = parse_shot(source, self.shot.file);
    self.source = std::move(source);
}

// The shot's typed values at `frame`, keys evaluated (no render opened): the shot file's JSON
// as it stands at that frame.
py::object values_at(const PyShot& self, py::object frame) {
    return from_json(shot_json_at(self.source, frame_arg(frame, "Shot.values_at: frame")));
}

}  // namespace

void bind_shot(py::module_& m) {
    py::class_<PyShot, std::shared_ptr<PyShot>> cls(m, "Shot", R"(A shot (docs/shot-file.md): camera, rigs near to far with their renders, blends, engine, outputs.

Parsed and checked when made, with the CLI's one-line messages (multirig.Error); input files are
not opened until validate(), analyze() or composite() need them (a shot without a camera takes
it from the first input's header).)");
    cls.def_static("load", [](py::object path) { return PyShot::load(path_arg(path, "Shot.load: path")); },
                   py::arg("path"),
                   R"(Reads a shot file. Relative paths in it are relative to its folder.)");
    cls.def_static("from_dict", &from_dict, py::arg("d"), py::arg("file") = "<dict>",
                   R"(A shot from a dict holding what a shot file holds.

file: the name messages give the shot ("<dict>: rigs[1].interaxial: must be > 0"); relative
paths in the dict are relative to its folder (the current folder for the default "<dict>").
It is also recorded in the outputs' multirig:shot attribute.)");
    cls.def("to_dict", [](const PyShot& s) { return from_json(s.source); },
            R"(The shot as a dict (a copy of what was loaded; paths as written there).)");
    cls.def("validate", &validate, py::arg("frame") = py::none(),
            py::arg("allow_inconsistent") = false,
            R"(Checks the blends as composite() does before any pixel: ranges, order, and disparity
consistency (p_m(start) < p_{m+1}(end)), reading `frame`'s first input (default 0) when the
shot has no camera. Raises multirig.Error with the CLI's message; with allow_inconsistent an
inconsistent blend is a MultirigWarning instead. Returns the warnings.)");
    cls.def("at", &at, py::arg("frame"),
            R"(The camera and rigs of `frame` as multirig composites it: the shot's typed values,
else its renders' headers (worldToCamera, worldToNDC, ...; docs/shot-file.md, "Cameras
from the renders"), checked against each other (multirig.Error as the CLI's). A dict:
{"frame", "camera": {width, height, focal_px, cx, cy, source}, "rigs": [{name,
interaxial, hit_px, convergence, source}], "blends": [{start, end, ...}]}: the frame's
values, its keys evaluated; the --stats entry's "rigs".)");
    cls.def("keys", &keys_of,
            R"(The keyed values (docs/shot-file.md, "Keys"): {"blends[0].start": {"keys": [[frame,
value], ...], "interp": "linear" | "step" | "smooth"}, ...}; {} for a still shot.)");
    cls.def("set_keys", &set_keys, py::arg("path"), py::arg("keys"), py::arg("interp") = "linear",
            R"(Sets a keyable value: path "blends[M].start" (end, ratio, tension) or
"rigs[K].interaxial" (convergence, hit_px); keys a number (the value, no keys) or a list of
[frame, value] pairs. The shot is checked again as a shot file is (multirig.Error with the
CLI's message, naming the key); on an error it is left as it was. to_dict() then holds the
keys, to save with json.dump.)");
    cls.def("values_at", &values_at, py::arg("frame"),
            R"(The shot's dict with every keyed value replaced by its value at `frame` (no render
opened): what that frame's stamp records. at(frame) gives the resolved camera, rigs and
blends, headers included.)");
    cls.def_property_readonly("file", [](const PyShot& s) { return s.shot.file; },
                              "The shot's file name (or from_dict's `file`).");
    cls.def_property_readonly(
        "has_frame_patterns", [](const PyShot& s) { return s.shot.has_frame_patterns(); },
        "True when a file name holds a frame pattern (#### or %04d): composite() needs frames.");
    cls.def("__repr__", [](const PyShot& s) {
        return "<multirig.Shot " + s.shot.file + ", " + std::to_string(s.shot.rigs.size()) +
               " rigs>";
    });
    m.def("analyze", &analyze, py::arg("shot"), py::kw_only(), py::arg("svg") = py::none(),
          R"(The composite's parallax in each blend, as `multirig analyze --json` prints it.

shot: a Shot or a shot file name. svg: also write the SVG plot and top view of cast rays there.
Returns a dict equal to the CLI's JSON: per blend the parallax table of the near rig, the far
rig and the composite, monotone / reversals, slope jumps (C1), and the consistency figures.
Inconsistent blends are MultirigWarnings, not errors (showing them is the point).)");
}

}  // namespace multirig::python
