#include "multirig/stereo/rig_config.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/base/regular_file.h"
#include "multirig/io/output_file.h"

namespace multirig {
using nlohmann::json;

std::string json_path(const std::string& where, const std::string& key) {
    if (where.empty()) return key;
    if (where.back() == ':') return where + " " + key;
    return where + "." + key;
}

namespace {
// Every exception of nlohmann's parser (a syntax error, out_of_range.406 for a number beyond
// double), without its "[json.exception.x.n] " prefix.
[[noreturn]] void throw_invalid_json(const std::string& file, const json::exception& e) {
    std::string what = e.what();
    if (what.rfind("[json.exception.", 0) == 0) what.erase(0, what.find("] ") + 2);
    // The parser quotes the token it stopped at, whole: a 5,000,000-digit number made a 5 MB line.
    if (what.size() > 160) what = what.substr(0, 160) + "...";
    throw Error(file, "invalid JSON: " + printable(what));
}

// nlohmann keeps the last of duplicate keys; a config that says a thing twice is refused instead.
// The parser's events are followed with a stack of open objects and arrays, to name the key's
// JSON path ("rigs[1].name").
constexpr size_t kMaxJsonDepth = 64;

class DuplicateKeyCheck {
public:
    explicit DuplicateKeyCheck(std::string file) : file_(std::move(file)) {}

    bool operator()(int /*depth*/, json::parse_event_t event, const json& parsed) {
        using E = json::parse_event_t;
        switch (event) {
            case E::object_start:
            case E::array_start:
                // Each level's path holds its parents': without a bound, 100,000 nested arrays
                // took minutes and gigabytes.
                if (open_.size() >= kMaxJsonDepth)
                    throw Error(file_, "nested deeper than " + std::to_string(kMaxJsonDepth) +
                                           " levels (no shot, scene or rigs file needs that)");
                open_.push_back({event == E::object_start, path(), 0, {}, {}});
                break;
            case E::object_end:
            case E::array_end:
                open_.pop_back();
                next_element();
                break;
            case E::key: {
                Open& o = open_.back();
                o.key = parsed.get<std::string>();
                if (!o.keys.insert(o.key).second) throw Error(path(), "duplicate key");
                break;
            }
            case E::value: next_element(); break;
        }
        return true;
    }

private:
    struct Open {
        bool object;
        std::string where;  // the JSON path of this object or array
        size_t index;       // the current element of an array
        std::set<std::string> keys;
        std::string key;  // the current key of an object
    };
    // The JSON path of the current element or key.
    std::string path() const {
        if (open_.empty()) return file_ + ":";
        const Open& o = open_.back();
        if (o.object) return json_path(o.where, printable(o.key));
        std::string item = o.where;
        if (item.back() == ':') item += ' ';
        return item.append("[").append(std::to_string(o.index)).append("]");
    }
    void next_element() {
        if (!open_.empty() && !open_.back().object) ++open_.back().index;
    }
    std::string file_;
    std::vector<Open> open_;
};

// The one parse of every config (shot, scene, rigs): syntax errors name the file, duplicate keys
// their JSON path.
json parse_config(std::string_view text, const std::string& file) {
    try {
        return json::parse(text, DuplicateKeyCheck(file));
    } catch (const json::exception& e) {
        throw_invalid_json(file, e);
    }
}

}  // namespace

json load_json_file(const std::string& path) {
    // A FIFO or a device is refused before it is read (regular_file.h): it would hang the run.
    return parse_config(read_regular_file(path, kJsonFileMaxBytes, "a shot, scene or rigs file"),
                        path);
}

json parse_json_text(std::string_view text, std::string file) {
    if (!file.empty() && file.back() == ':') file.pop_back();
    return parse_config(text, file);
}

void json_check_keys(const json& j, const std::vector<std::string>& allowed,
                     const std::string& where) {
    if (!j.is_object()) throw Error(where, "must be a JSON object");
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool known = false;
        for (const auto& a : allowed) known = known || a == it.key();
        if (!known) throw Error(json_path(where, printable(it.key())), "unknown key");
    }
}

double json_number(const json& j, const std::string& key, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) throw Error(json_path(where, key), "missing");
    const json& v = j.at(key);
    if (!v.is_number()) throw Error(json_path(where, key), "must be a number");
    double d = v.get<double>();
    if (!std::isfinite(d)) throw Error(json_path(where, key), "must be finite");
    return d;
}

double json_number_or(const json& j, const std::string& key, double fallback,
                      const std::string& where) {
    if (!j.is_object() || !j.contains(key)) return fallback;
    return json_number(j, key, where);
}

bool json_bool_or(const json& j, const std::string& key, bool fallback, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) return fallback;
    const json& v = j.at(key);
    if (!v.is_boolean()) throw Error(json_path(where, key), "must be true or false");
    return v.get<bool>();
}

std::string json_string(const json& j, const std::string& key, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) throw Error(json_path(where, key), "missing");
    const json& v = j.at(key);
    if (!v.is_string()) throw Error(json_path(where, key), "must be a string");
    return v.get<std::string>();
}

std::string json_string_or(const json& j, const std::string& key, const std::string& fallback,
                           const std::string& where) {
    if (!j.is_object() || !j.contains(key)) return fallback;
    return json_string(j, key, where);
}

namespace {
// A principal point within one image size of the image ([-size, 2 size] pixels; default the centre).
double principal_point(const json& j, const char* key, int size, const std::string& where) {
    const double v = json_number_or(j, key, size / 2.0, where);
    if (v < -size || v > 2.0 * size)
        throw Error(json_path(where, key), "must be in [" + format_number(-size) + ", " +
                                               format_number(2.0 * size) + "] (pixels), got " +
                                               format_number(v));
    return v;
}
}  // namespace

Camera parse_camera(const json& j, const std::string& where) {
    json_check_keys(j, {"width", "height", "focal_px", "hfov_deg", "focal_mm", "aperture_mm", "cx",
                        "cy"},
                    where);
    Camera cam;
    double w = json_number(j, "width", where), h = json_number(j, "height", where);
    if (w < 1 || w > 65536 || w != std::floor(w))
        throw Error(json_path(where, "width"), "must be a whole number in [1, 65536]");
    if (h < 1 || h > 65536 || h != std::floor(h))
        throw Error(json_path(where, "height"), "must be a whole number in [1, 65536]");
    cam.width = int(w);
    cam.height = int(h);
    int given = int(j.contains("focal_px")) + int(j.contains("hfov_deg")) +
                int(j.contains("focal_mm") || j.contains("aperture_mm"));
    if (given != 1)
        throw Error(where, "give exactly one of focal_px, hfov_deg, or focal_mm with aperture_mm");
    if (j.contains("focal_px")) {
        cam.focal_px = json_number(j, "focal_px", where);
        if (cam.focal_px <= 0) throw Error(json_path(where, "focal_px"), "must be > 0");
    } else if (j.contains("hfov_deg")) {
        double fov = json_number(j, "hfov_deg", where);
        if (fov <= 0 || fov >= 180) throw Error(json_path(where, "hfov_deg"), "must be in (0, 180)");
        cam.focal_px = cam.width / 2.0 / std::tan(fov * std::numbers::pi / 360.0);
    } else {
        double fmm = json_number(j, "focal_mm", where);
        double amm = json_number(j, "aperture_mm", where);
        if (fmm <= 0) throw Error(json_path(where, "focal_mm"), "must be > 0");
        if (amm <= 0) throw Error(json_path(where, "aperture_mm"), "must be > 0");
        cam.focal_px = fmm / amm * cam.width;
    }
    // Beyond these no lens is real, and the cast rays' arithmetic would lose its precision.
    if (!(cam.focal_px <= kFocalPxMax))
        throw Error(where, "focal length " + format_number(cam.focal_px) + " px is more than " +
                               format_number(kFocalPxMax) + " px");
    cam.cx = principal_point(j, "cx", cam.width, where);
    cam.cy = principal_point(j, "cy", cam.height, where);
    return cam;
}

Rig parse_rig(const json& j, const Camera& camera, const std::string& where) {
    // Shot files add per-rig input keys; the caller checks unknown keys against its own list.
    if (!j.is_object()) throw Error(where, "must be a JSON object");
    Rig rig;
    rig.name = json_string(j, "name", where);
    if (rig.name.empty()) throw Error(json_path(where, "name"), "must not be empty");
    // Rig names name files, views and messages: a control character (a NUL, an escape) in one
    // would cut a name short or reach the terminal.
    if (holds_control_character(rig.name))
        throw Error(json_path(where, "name"), echoed(rig.name) + " holds a control character");
    rig.interaxial = json_number(j, "interaxial", where);
    if (rig.interaxial <= 0) throw Error(json_path(where, "interaxial"), "must be > 0");
    bool zc = j.contains("convergence"), hit = j.contains("hit_px");
    if (zc == hit) throw Error(where, "give exactly one of convergence or hit_px");
    if (zc) {
        double c = json_number(j, "convergence", where);
        if (c <= 0) throw Error(json_path(where, "convergence"), "must be > 0");
        rig.hit_px = rig.hit_for_convergence(camera, c);
    } else {
        rig.hit_px = json_number(j, "hit_px", where);
    }
    return rig;
}

ClipPlanes parse_clip_planes(const json& j, const std::string& where) {
    ClipPlanes c;
    c.near = json_number_or(j, "near", 0.0, where);
    if (c.near < 0)
        throw Error(json_path(where, "near"), "must be >= 0, got " + format_number(c.near));
    c.far = json_number_or(j, "far", c.far, where);
    if (!(c.far > c.near))
        throw Error(json_path(where, "far"), "must be greater than near (" +
                                                 format_number(c.near) + "), got " +
                                                 format_number(c.far));
    return c;
}

RigSet parse_rig_set(const json& j, const std::string& where) {
    json_check_keys(j, {"camera", "rigs"}, where);
    RigSet set;
    if (!j.contains("camera")) throw Error(json_path(where, "camera"), "missing");
    set.camera = parse_camera(j.at("camera"), json_path(where, "camera"));
    if (!j.contains("rigs") || !j.at("rigs").is_array() || j.at("rigs").empty())
        throw Error(json_path(where, "rigs"), "must be a non-empty array");
    const json& rigs = j.at("rigs");
    if (rigs.size() > kRigsMax)
        throw Error(json_path(where, "rigs"), "has " + std::to_string(rigs.size()) +
                                                  " rigs, more than " + std::to_string(kRigsMax));
    for (size_t k = 0; k < rigs.size(); ++k) {
        std::string w = json_path(where, "rigs[" + std::to_string(k) + "]");
        json_check_keys(rigs[k], {"name", "interaxial", "convergence", "hit_px", "near", "far"},
                        w);
        set.rigs.push_back(parse_rig(rigs[k], set.camera, w));
        set.clips.push_back(parse_clip_planes(rigs[k], w));
        for (size_t q = 0; q < k; ++q)
            if (set.rigs[q].name == set.rigs[k].name)
                throw Error(w + ".name", "duplicate rig name '" + set.rigs[k].name + "'");
    }
    return set;
}

RigSet load_rig_set(const std::string& path) {
    return parse_rig_set(load_json_file(path), path + ":");
}

}  // namespace multirig
