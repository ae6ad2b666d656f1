#include "multirig/pipeline/shot.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/stereo/rig_config.h"

namespace multirig {
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string resolve(const fs::path& base, const std::string& name) {
    fs::path p(name);
    return p.is_absolute() ? p.string() : (base / p).lexically_normal().string();
}

std::vector<std::string> path_list(const json& j, const fs::path& base, const std::string& where) {
    std::vector<std::string> out;
    if (j.is_string()) {
        out.push_back(resolve(base, j.get<std::string>()));
    } else if (j.is_array() && !j.empty()) {
        for (size_t i = 0; i < j.size(); ++i) {
            if (!j[i].is_string() || j[i].get<std::string>().empty())
                throw Error(where + "[" + std::to_string(i) + "]", "must be a file name");
            out.push_back(resolve(base, j[i].get<std::string>()));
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
        list += (list.empty() ? "" : ", ") + std::string(n);
    }
    throw Error(json_path(where, key), "'" + s + "' is not one of " + list);
}

}  // namespace

bool Shot::has_frame_patterns() const {
    for (const auto& r : rigs)
        for (const auto& e : r.eyes)
            for (const auto& p : e.passes)
                if (has_frame_pattern(p)) return true;
    for (const auto* p : {&output.left, &output.right, &output.stereo, &output.preview})
        if (has_frame_pattern(*p)) return true;
    return false;
}

Shot parse_shot(const json& j, const std::string& file, const std::optional<Camera>& header_camera) {
    const std::string root = file + ":";
    json_check_keys(j, {"camera", "depth", "rigs", "blends", "engine", "output"}, root);
    fs::path base = fs::path(file).parent_path();
    Shot shot;
    shot.file = file;
    if (j.contains("camera"))
        shot.camera = parse_camera(j.at("camera"), json_path(root, "camera"));
    // Without a camera (it then comes from the renders' headers), rigs given by convergence get
    // a provisional HIT from f = 1; load_shot_with_camera parses again with the real camera.
    Camera camera_for_rigs;
    camera_for_rigs.focal_px = 1;
    if (shot.camera)
        camera_for_rigs = *shot.camera;
    else if (header_camera)
        camera_for_rigs = *header_camera;
    shot.depth = one_of(j, "depth", DepthKind::Planar,
                        {{"planar", DepthKind::Planar}, {"radial", DepthKind::Radial}}, root);

    if (!j.contains("rigs") || !j.at("rigs").is_array())
        throw Error(json_path(root, "rigs"), "must be an array of rigs, near to far");
    const json& rigs = j.at("rigs");
    if (rigs.size() < 2) throw Error(json_path(root, "rigs"), "needs at least two rigs");
    for (size_t k = 0; k < rigs.size(); ++k) {
        std::string w = json_path(root, "rigs[" + std::to_string(k) + "]");
        const json& r = rigs[k];
        json_check_keys(r, {"name", "interaxial", "convergence", "hit_px", "left", "right", "views"},
                        w);
        ShotRig sr;
        sr.rig = parse_rig(r, camera_for_rigs, w);
        for (size_t q = 0; q < shot.rigs.size(); ++q)
            if (shot.rigs[q].rig.name == sr.rig.name)
                throw Error(json_path(w, "name"), "duplicate rig name '" + sr.rig.name + "'");
        bool views = r.contains("views");
        bool eyes = r.contains("left") || r.contains("right");
        if (views == eyes)
            throw Error(w, "give either \"left\" and \"right\", or \"views\" (a multi-view file)");
        if (views) {
            if (!r.at("views").is_string() || r.at("views").get<std::string>().empty())
                throw Error(json_path(w, "views"), "must be a file name");
            std::string p = resolve(base, r.at("views").get<std::string>());
            sr.eyes[0] = {{p}, "left"};
            sr.eyes[1] = {{p}, "right"};
        } else {
            for (const char* key : {"left", "right"})
                if (!r.contains(key)) throw Error(json_path(w, key), "missing");
            sr.eyes[0].passes = path_list(r.at("left"), base, json_path(w, "left"));
            sr.eyes[1].passes = path_list(r.at("right"), base, json_path(w, "right"));
        }
        shot.rigs.push_back(std::move(sr));
    }

    if (!j.contains("blends") || !j.at("blends").is_array())
        throw Error(json_path(root, "blends"), "must be an array with one blend per pair of rigs");
    const json& blends = j.at("blends");
    if (blends.size() != rigs.size() - 1)
        throw Error(json_path(root, "blends"),
                    "has " + std::to_string(blends.size()) + " blends for " +
                        std::to_string(rigs.size()) + " rigs (needs one per neighbouring pair)");
    for (size_t m = 0; m < blends.size(); ++m)
        shot.blends.push_back(
            parse_blend_settings(blends[m], json_path(root, "blends[" + std::to_string(m) + "]")));

    if (j.contains("engine"))
        shot.engine = parse_engine_kind(json_string(j, "engine", root), json_path(root, "engine"));

    if (!j.contains("output")) throw Error(json_path(root, "output"), "missing");
    const json& o = j.at("output");
    std::string ow = json_path(root, "output");
    json_check_keys(o, {"left", "right", "stereo", "deep", "parallax", "preview"}, ow);
    auto out_path = [&](const char* key) {
        std::string s = json_string_or(o, key, "", ow);
        return s.empty() ? s : resolve(base, s);
    };
    shot.output.left = out_path("left");
    shot.output.right = out_path("right");
    shot.output.stereo = out_path("stereo");
    shot.output.preview = out_path("preview");
    for (const char* key : {"deep", "parallax"}) {
        if (!o.contains(key)) continue;
        if (!o.at(key).is_boolean()) throw Error(json_path(ow, key), "must be true or false");
    }
    shot.output.deep = o.value("deep", false);
    shot.output.parallax = o.value("parallax", false);
    if (shot.output.left.empty() && shot.output.right.empty() && shot.output.stereo.empty() &&
        shot.output.preview.empty())
        throw Error(ow, "names no output (give left/right, stereo or preview)");
    if (shot.output.deep && shot.output.left.empty() && shot.output.right.empty())
        throw Error(json_path(ow, "deep"), "needs \"left\" or \"right\" to name the deep files");
    return shot;
}

Shot load_shot(const std::string& file, const std::optional<Camera>& header_camera) {
    return parse_shot(load_json_file(file), file, header_camera);
}

}  // namespace multirig
