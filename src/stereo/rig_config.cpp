#include "multirig/stereo/rig_config.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/io/output_file.h"

namespace multirig {
using nlohmann::json;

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
