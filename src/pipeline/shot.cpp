#include "multirig/pipeline/shot.h"

#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfHeader.h>

#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot_files.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/stereo/rig_config.h"

namespace multirig {
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// The shot's folder with its trailing separator when it holds a character of a frame token;
// "" otherwise (its names are then joined and made lexically normal as a whole).
std::string literal_folder(const fs::path& base) {
    const std::string b = base.string();
    if (b.find_first_of("#%") == std::string::npos) return "";
    return b.back() == '/' ? b : b + "/";
}

// An input's name, relative to the shot's folder. A control character is refused: a NUL would
// cut the name short where the file is opened ("fg.exr\0junk" read fg.exr). A folder that holds
// a frame token's character is kept as it is before the name (Shot::folder), so that the name
// alone is searched for the token.
std::string resolve(const fs::path& base, const std::string& name, const std::string& where) {
    if (holds_control_character(name))
        throw Error(where, echoed(name) + " holds a control character");
    fs::path p(name);
    if (p.is_absolute()) return p.string();
    const std::string folder = literal_folder(base);
    if (!folder.empty()) return folder + p.lexically_normal().string();
    return (base / p).lexically_normal().string();
}

std::vector<std::string> path_list(const json& j, const fs::path& base, const std::string& where) {
    std::vector<std::string> out;
    if (j.is_string()) {
        out.push_back(resolve(base, j.get<std::string>(), where));
    } else if (j.is_array() && !j.empty()) {
        for (size_t i = 0; i < j.size(); ++i) {
            if (!j[i].is_string() || j[i].get<std::string>().empty())
                throw Error(where + "[" + std::to_string(i) + "]", "must be a file name");
            out.push_back(resolve(base, j[i].get<std::string>(), where + "[" + std::to_string(i) + "]"));
        }
    } else {
        throw Error(where, "must be a file name or a non-empty list of file names");
    }
    for (const auto& p : out)
        if (p.empty()) throw Error(where, "must not be empty");
    return out;
}

template <typename Enum>
Enum one_of(const json& j, const std::string& key, Enum fallback,
            const std::vector<std::pair<const char*, Enum>>& names, const std::string& where) {
    if (!j.contains(key)) return fallback;
    std::string s = json_string(j, key, where);
    std::string list;
    for (const auto& [n, v] : names) {
        if (s == n) return v;
        list.append(list.empty() ? "" : ", ").append(n);
    }
    throw Error(json_path(where, key), "'" + s + "' is not one of " + list);
}

// The renders of one rig: "left" and "right" (files or lists of passes), or "views".
void parse_rig_inputs(const json& r, const fs::path& base, const std::string& w, ShotRig& sr) {
    const bool views = r.contains("views");
    const bool eyes = r.contains("left") || r.contains("right");
    if (views == eyes)
        throw Error(w, "give either \"left\" and \"right\", or \"views\" (a multi-view file)");
    if (views) {
        if (!r.at("views").is_string() || r.at("views").get<std::string>().empty())
            throw Error(json_path(w, "views"), "must be a file name");
        std::string p = resolve(base, r.at("views").get<std::string>(), json_path(w, "views"));
        sr.eyes[0] = {{p}, "left"};
        sr.eyes[1] = {{p}, "right"};
        return;
    }
    for (const char* key : {"left", "right"})
        if (!r.contains(key)) throw Error(json_path(w, key), "missing");
    sr.eyes[0].passes = path_list(r.at("left"), base, json_path(w, "left"));
    sr.eyes[1].passes = path_list(r.at("right"), base, json_path(w, "right"));
}

// `camera` gives the HIT of rigs given by convergence (a stand-in when the shot has none yet:
// parse_shot then marks those HITs unknown).
std::vector<ShotRig> parse_rigs(const json& j, const Camera& camera, const fs::path& base,
                                const std::string& root) {
    if (!j.contains("rigs") || !j.at("rigs").is_array())
        throw Error(json_path(root, "rigs"), "must be an array of rigs, near to far");
    const json& rigs = j.at("rigs");
    if (rigs.size() < 2) throw Error(json_path(root, "rigs"), "needs at least two rigs");
    if (rigs.size() > kRigsMax)
        throw Error(json_path(root, "rigs"), "has " + std::to_string(rigs.size()) +
                                                 " rigs, more than " + std::to_string(kRigsMax));
    std::vector<ShotRig> out;
    for (size_t k = 0; k < rigs.size(); ++k) {
        std::string w = json_path(root, "rigs[" + std::to_string(k) + "]");
        const json& r = rigs[k];
        json_check_keys(
            r, {"name", "interaxial", "convergence", "hit_px", "left", "right", "views"}, w);
        ShotRig sr;
        const int typed = int(r.contains("interaxial")) + int(r.contains("convergence")) +
                          int(r.contains("hit_px"));
        if (typed == 0 && r.is_object()) {
            // Every value from the renders' headers, frame by frame (frame_rigs.h).
            sr.given = false;
            Rig named = parse_rig(json{{"name", r.value("name", json())}, {"interaxial", 1},
                                       {"hit_px", 0}},
                                  camera, w);
            sr.rig.name = named.name;
            sr.rig.interaxial = sr.rig.hit_px = std::numeric_limits<double>::quiet_NaN();
        } else {
            if (!r.contains("interaxial") && r.is_object())
                throw Error(json_path(w, "interaxial"),
                            "missing: give interaxial with one of convergence or hit_px, or "
                            "none of them (the renders' headers give them)");
            sr.rig = parse_rig(r, camera, w);
        }
        if (r.contains("convergence")) sr.convergence = json_number(r, "convergence", w);
        for (const ShotRig& q : out)
            if (q.rig.name == sr.rig.name)
                throw Error(json_path(w, "name"), "duplicate rig name '" + sr.rig.name + "'");
        parse_rig_inputs(r, base, w, sr);
        out.push_back(std::move(sr));
    }
    return out;
}

std::vector<BlendSettings> parse_blends(const json& j, size_t rigs, const std::string& root) {
    if (!j.contains("blends") || !j.at("blends").is_array())
        throw Error(json_path(root, "blends"), "must be an array with one blend per pair of rigs");
    const json& blends = j.at("blends");
    if (blends.size() != rigs - 1)
        throw Error(json_path(root, "blends"), "has " + std::to_string(blends.size()) +
                                                   " blends for " + std::to_string(rigs) +
                                                   " rigs (needs one per neighbouring pair)");
    std::vector<BlendSettings> out;
    for (size_t m = 0; m < blends.size(); ++m)
        out.push_back(
            parse_blend_settings(blends[m], json_path(root, "blends[" + std::to_string(m) + "]")));
    return out;
}

// output.ocio: {"config", "display", "view", "colorspace"}, each a string, the config a file
// relative to the shot. Opened by the frame job's caller (io/display_transform.h), not here: the
// command's --ocio may replace the config.
DisplaySettings parse_ocio(const json& o, const fs::path& base, const std::string& ow) {
    DisplaySettings d;
    d.where = json_path(ow, "ocio");
    if (!o.contains("ocio")) return d;
    const json& c = o.at("ocio");
    if (!c.is_object()) throw Error(d.where, "must be an object {config, display, view, colorspace}");
    json_check_keys(c, {"config", "display", "view", "colorspace"}, d.where);
    for (const char* key : {"config", "display", "view", "colorspace"})
        if (c.contains(key) && json_string(c, key, d.where).empty())
            throw Error(json_path(d.where, key), "must not be empty");
    if (c.contains("config")) {
        d.config = resolve(base, json_string(c, "config", d.where), json_path(d.where, "config"));
        d.config_where = json_path(d.where, "config");
    }
    d.display = json_string_or(c, "display", "", d.where);
    d.view = json_string_or(c, "view", "", d.where);
    d.colorspace = json_string_or(c, "colorspace", "", d.where);
    return d;
}

// output.floating_window: a width in whole pixels (0: none) or "auto" (qc_settings.h).
FloatingWindowSetting parse_floating_window(const json& o, const std::string& ow) {
    FloatingWindowSetting fw;
    if (!o.contains("floating_window")) return fw;
    const std::string w = json_path(ow, "floating_window");
    const json& v = o.at("floating_window");
    if (v.is_string() && v.get<std::string>() == "auto") {
        fw.mode = FloatingWindowSetting::Mode::Auto;
        return fw;
    }
    if (!v.is_number_integer() || v.get<double>() < 0 || v.get<double>() > 1e6)
        throw Error(w, "must be a width in whole pixels (0 or more) or \"auto\"");
    fw.px = v.get<int>();
    if (fw.px > 0) fw.mode = FloatingWindowSetting::Mode::Width;
    return fw;
}

// "qc": {"limits": "tv"}, {"limits": "cinema", "screen_width_m": W[, "negative_factor": F]} or
// {"min_pct": A, "max_pct": B} (docs/qc.md); absent: tv.
QcLimits parse_qc(const json& j, const std::string& root) {
    if (!j.contains("qc")) return QcLimits::tv();
    const std::string w = json_path(root, "qc");
    const json& q = j.at("qc");
    if (!q.is_object()) throw Error(w, "must be an object");
    json_check_keys(q, {"limits", "screen_width_m", "negative_factor", "min_pct", "max_pct"}, w);
    const bool numbers = q.contains("min_pct") || q.contains("max_pct");
    const std::string preset = json_string_or(q, "limits", numbers ? "numbers" : "tv", w);
    const auto only_with = [&](const char* key, const char* with) {
        if (q.contains(key))
            throw Error(json_path(w, key), std::string("is only for \"limits\": \"") + with + "\"");
    };
    if (preset != "cinema") {
        only_with("screen_width_m", "cinema");
        only_with("negative_factor", "cinema");
    }
    if (preset != "numbers") {
        only_with("min_pct", "numbers");
        only_with("max_pct", "numbers");
    }
    if (preset == "tv") return QcLimits::tv();
    if (preset == "cinema") {
        const double width = json_number(q, "screen_width_m", w);
        if (!(width > 0)) throw Error(json_path(w, "screen_width_m"), "must be > 0 (metres)");
        const double factor =
            json_number_or(q, "negative_factor", QcLimits::kCinemaNegativeFactor, w);
        if (!(factor > 0)) throw Error(json_path(w, "negative_factor"), "must be > 0");
        return QcLimits::cinema(width, factor);
    }
    if (preset == "numbers") {
        const double lo = json_number(q, "min_pct", w), hi = json_number(q, "max_pct", w);
        if (!(lo < hi))
            throw Error(json_path(w, "min_pct"), "must be below max_pct (" + format_number(lo) +
                                                     " >= " + format_number(hi) + ")");
        return QcLimits::numbers(lo, hi);
    }
    throw Error(json_path(w, "limits"), "'" + preset + "' is not one of tv, cinema, numbers");
}

// A floating window of a given width is at most half the image (the shot's camera known).
void check_floating_window(const Shot& shot) {
    const FloatingWindowSetting& fw = shot.output.floating_window;
    if (!shot.camera || fw.mode != FloatingWindowSetting::Mode::Width) return;
    const int half = shot.camera->width / 2;
    if (fw.px > half)
        throw Error(shot.file + ": output.floating_window",
                    std::to_string(fw.px) + " px is wider than half the image (" +
                        std::to_string(half) + " px)");
}

ShotOutput parse_output(const json& j, const fs::path& base, const std::string& root) {
    if (!j.contains("output")) throw Error(json_path(root, "output"), "missing");
    const json& o = j.at("output");
    const std::string ow = json_path(root, "output");
    json_check_keys(
        o, {"left", "right", "stereo", "deep", "parallax", "preview", "ocio", "floating_window"},
        ow);
    // A key given names a file: an empty name is an error, not "no output".
    auto out_path = [&](const char* key) {
        if (!o.contains(key)) return std::string();
        const std::string s = json_string(o, key, ow);
        // A preview is a prefix (".sbs.png" and ".anaglyph.png" are added): no extension.
        if (std::string_view(key) == "preview")
            check_output_name(s, {}, json_path(ow, key));
        else
            check_output_name(s, {".exr"}, json_path(ow, key));
        return resolve(base, s, json_path(ow, key));
    };
    ShotOutput out;
    out.left = out_path("left");
    out.right = out_path("right");
    out.stereo = out_path("stereo");
    out.preview = out_path("preview");
    for (const char* key : {"deep", "parallax"})
        if (o.contains(key) && !o.at(key).is_boolean())
            throw Error(json_path(ow, key), "must be true or false");
    out.deep = o.value("deep", false);
    out.parallax = o.value("parallax", false);
    out.ocio = parse_ocio(o, base, ow);
    out.floating_window = parse_floating_window(o, ow);
    if (out.left.empty() && out.right.empty() && out.stereo.empty() && out.preview.empty())
        throw Error(ow, "names no output (give left/right, stereo or preview)");
    if (out.deep && out.left.empty() && out.right.empty())
        throw Error(json_path(ow, "deep"), "needs \"left\" or \"right\" to name the deep files");
    return out;
}

// "camera": width and height, and any of the lens keys and cx, cy (what is missing comes from
// each frame's first render, frame_rigs.h). `camera` gets the centre for cx, cy not given.
CameraSpec parse_camera_spec(const json& j, const std::string& where, std::optional<Camera>& camera) {
    CameraSpec spec;
    spec.block = true;
    const bool lens = j.is_object() && (j.contains("focal_px") || j.contains("hfov_deg") ||
                                        j.contains("focal_mm") || j.contains("aperture_mm"));
    json full = j;
    if (!lens && j.is_object()) full["focal_px"] = 1.0;  // a stand-in, validated then dropped
    const Camera cam = parse_camera(full, where);
    spec.width = cam.width;
    spec.height = cam.height;
    if (lens) {
        spec.focal_px = cam.focal_px;
        camera = cam;
    }
    if (j.contains("cx")) spec.cx = cam.cx;
    if (j.contains("cy")) spec.cy = cam.cy;
    return spec;
}

}  // namespace

bool Shot::has_frame_patterns() const {
    for (const auto& r : rigs)
        for (const auto& e : r.eyes)
            for (const auto& p : e.passes)
                if (has_frame_pattern(p, literal_length(p))) return true;
    for (const auto* p : {&output.left, &output.right, &output.stereo, &output.preview})
        if (has_frame_pattern(*p, literal_length(*p))) return true;
    return false;
}

size_t Shot::literal_length(const std::string& name) const {
    return !folder.empty() && name.compare(0, folder.size(), folder) == 0 ? folder.size() : 0;
}

std::string Shot::name_at(const std::string& name, int frame) const {
    return expand_frame(name, frame, literal_length(name));
}

bool Shot::needs_headers() const {
    if (!camera) return true;
    for (const ShotRig& r : rigs)
        if (!r.given) return true;
    return false;
}

std::vector<Rig> Shot::rig_list() const {
    std::vector<Rig> out;
    for (const ShotRig& r : rigs) out.push_back(r.rig);
    return out;
}

Shot parse_shot(const json& file_json, const std::string& file, std::optional<int> camera_frame) {
    const std::string root = file + ":";
    json_check_keys(file_json,
                    {"camera", "depth", "rigs", "blends", "engine", "output", "qc",
                     "header_cameras"},
                    root);
    const fs::path base = fs::path(file).parent_path();
    Shot shot;
    // The keyed values come out first: the rest is parsed as the still shot at their first keys.
    const json j = take_shot_keys(file_json, root, shot.keys);
    shot.file = file;
    shot.folder = literal_folder(base);
    if (j.contains("camera"))
        shot.camera_spec = parse_camera_spec(j.at("camera"), json_path(root, "camera"), shot.camera);
    shot.header_cameras =
        one_of(j, "header_cameras", HeaderCameras::Check,
               {{"check", HeaderCameras::Check}, {"override", HeaderCameras::Override}}, root);
    shot.depth = one_of(j, "depth", DepthKind::Planar,
                        {{"planar", DepthKind::Planar}, {"radial", DepthKind::Radial}}, root);
    // Without a camera the rigs are validated with a stand-in focal length and the HIT of those
    // given by convergence is unknown (NaN) until resolve_camera.
    Camera stand_in;
    stand_in.focal_px = 1;
    shot.rigs = parse_rigs(j, shot.camera.value_or(stand_in), base, root);
    if (!shot.camera)
        for (ShotRig& r : shot.rigs)
            if (r.convergence) r.rig.hit_px = std::numeric_limits<double>::quiet_NaN();
    shot.blends = parse_blends(j, shot.rigs.size(), root);
    if (j.contains("engine"))
        shot.engine = parse_engine_kind(json_string(j, "engine", root), json_path(root, "engine"));
    shot.output = parse_output(j, base, root);
    shot.qc = parse_qc(j, root);
    check_floating_window(shot);
    // Names compared with their frame patterns expanded at one frame: the same pattern given
    // twice, or two spellings of it (#### and %04d), meet there.
    const ShotFiles files = shot_files(shot, 1);
    check_distinct_files(files.outputs, files.inputs);
    if (camera_frame) resolve_camera(shot, *camera_frame);
    return shot;
}

Shot load_shot(const std::string& file, std::optional<int> camera_frame) {
    return parse_shot(load_json_file(file), file, camera_frame);
}

void resolve_camera(Shot& shot, int frame) {
    if (shot.needs_headers())
        shot = shot_at_frame(shot, resolve_frame_rigs(shot, frame));
    else if (!shot.keys.empty())
        shot = shot_values_at(shot, frame);  // the frame's values without opening a render
    check_floating_window(shot);
}

const Camera& shot_camera(const Shot& shot) {
    if (!shot.camera)
        throw Error(shot.file + ": camera",
                    "missing, and not read from a render yet (resolve_camera, or load the shot "
                    "with the frame whose render gives it)");
    return *shot.camera;
}

std::vector<std::string> validate_shot(const Shot& shot, bool allow_inconsistent) {
    return validate_blends(shot_camera(shot), shot.rig_list(), shot.blends, allow_inconsistent,
                           shot.file + ":");
}

std::unique_ptr<DeepExrReader> open_render(const Shot& shot, const EyeInputs& in, size_t pass,
                                           Eye e, int frame, size_t max_memory, int threads) {
    const std::string path = shot.name_at(in.passes.at(pass), frame);
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);  // never throws (a symlink loop: ELOOP)
    if (st.type() == fs::file_type::not_found) throw Error(path, "missing input (no such file)");
    if (ec) throw Error(path, "cannot open file: " + ec.message());
    ReadOptions ro;
    ro.view = in.view;
    ro.max_memory = max_memory;
    ro.threads = threads;
    auto reader = std::make_unique<DeepExrReader>(path, ro);
    const std::string eye = to_string(e);
    if (in.view.empty() && !reader->views().empty() && reader->view() != eye) {
        ro.view = eye;
        reader = std::make_unique<DeepExrReader>(path, ro);
    }
    return reader;
}

std::optional<double> render_focal_px(const Imf::Header& header) {
    if (auto* d = header.findTypedAttribute<Imf::DoubleAttribute>("multirig:focal_px"))
        return d->value();
    if (auto* f = header.findTypedAttribute<Imf::FloatAttribute>("multirig:focal_px"))
        return f->value();
    return std::nullopt;
}

}  // namespace multirig
