#include "multirig/pipeline/frame_rigs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/io/exr_reader.h"
#include "multirig/stereo/eye_pair.h"
#include "multirig/stereo/rig_config.h"

namespace multirig {
using nlohmann::json;

namespace {

std::string rig_path(const Shot& shot, size_t k) {
    return shot.file + ": rigs[" + std::to_string(k) + "]";
}

std::string frame_text(int frame) { return "the renders of frame " + std::to_string(frame); }

double relative(double a, double b) {
    return std::abs(a - b) / std::max({std::abs(a), std::abs(b), 1e-300});
}

// A typed value against its header's: Error, or with "override" a warning.
void disagree(const Shot& shot, const std::string& where, const std::string& problem,
              FrameRigs& out) {
    if (shot.header_cameras == HeaderCameras::Check) throw Error(where, problem);
    out.warnings.push_back(where + ": " + problem +
                           "; the shot's value is used (header_cameras: override)");
}

std::string files_of(const RenderCameras& cameras, size_t k) {
    namespace fs = std::filesystem;
    return fs::path(cameras[k][0].path).filename().string() + ", " +
           fs::path(cameras[k][1].path).filename().string();
}

// The camera: the shot's "camera" where it gives a value, else rig 0's pair.
Camera frame_camera(const Shot& shot, int frame, const RenderCameras& cameras,
                    const EyePair& p0, FrameRigs& out) {
    const CameraSpec& spec = shot.camera_spec;
    Camera cam;
    cam.width = spec.block ? spec.width : cameras[0][0].width;
    cam.height = spec.block ? spec.height : cameras[0][0].height;
    const std::string where = shot.file + ": camera";
    if (spec.focal_px) {
        cam.focal_px = *spec.focal_px;
        out.camera_source = "shot";
        if (p0.focal_px && relative(*spec.focal_px, *p0.focal_px) > 1e-5)
            disagree(shot, where + ".focal_px",
                     format_number(*spec.focal_px) + " but " + frame_text(frame) + " say " +
                         format_number(*p0.focal_px) + " (" + p0.lens_source + ")",
                     out);
    } else if (p0.focal_px) {
        cam.focal_px = *p0.focal_px;
        out.camera_source = p0.lens_source;
    } else {
        throw Error(where, "gives no focal length, and " + cameras[0][0].path +
                               " has no camera attributes to take it from (worldToNDC, "
                               "screenWindowWidth, cameraFocalLength, nuke/camera/focal, "
                               "multirig:focal_px)");
    }
    if (!(cam.focal_px <= kFocalPxMax))
        throw Error(where, "focal length " + format_number(cam.focal_px) + " px (" +
                               out.camera_source + ") is more than " +
                               format_number(kFocalPxMax) + " px");
    cam.cx = spec.cx ? *spec.cx : p0.cx.value_or(cam.width / 2.0);
    cam.cy = spec.cy ? *spec.cy : p0.cy.value_or(cam.height / 2.0);
    return cam;
}

// The depths where rig k meets its blends (the start of its far blend, the end of its near one).
std::vector<double> blend_ends(const Shot& shot, size_t k) {
    std::vector<double> z;
    if (k < shot.blends.size()) z.push_back(shot.blends[k].start);
    if (k > 0) z.push_back(shot.blends[k - 1].end);
    return z;
}

// A typed rig against its headers: parallax at the ends of its blends within the agreement.
void check_typed_rig(const Shot& shot, size_t k, int frame, const Camera& cam, const Rig& typed,
                     const Rig& header, double header_f, const EyePair& p, FrameRigs& out) {
    Camera hc = cam;
    hc.focal_px = header_f;
    double worst = 0;
    for (double z : blend_ends(shot, k))
        worst = std::max(worst, std::abs(typed.parallax(cam, z) - header.parallax(hc, z)));
    if (worst <= kParallaxAgreementPx) return;
    const ShotRig& sr = shot.rigs[k];
    std::string key = "hit_px", attribute = p.lens_source.empty() ? p.pose_source : p.lens_source;
    double given = typed.hit_px, read = header.hit_px;
    if (relative(typed.interaxial, header.interaxial) > 1e-6) {
        key = "interaxial", attribute = p.pose_source;
        given = typed.interaxial, read = header.interaxial;
    } else if (sr.convergence) {
        key = "convergence", given = *sr.convergence, read = header.convergence(hc);
    }
    disagree(shot, json_path(rig_path(shot, k), key),
             format_number(given) + " but " + frame_text(frame) + " say " + format_number(read) +
                 " (" + attribute + "; the parallax differs by " + format_number(worst) +
                 " px at the blend ends, more than " + format_number(kParallaxAgreementPx) + ")",
             out);
}

// Rig k's values for the frame, and where they came from.
Rig frame_rig(const Shot& shot, size_t k, int frame, const Camera& cam,
              const RenderCameras& cameras, const EyePair& p, FrameRigs& out) {
    const ShotRig& sr = shot.rigs[k];
    Rig header;
    header.name = sr.rig.name;
    if (p.interaxial) {
        header.interaxial = *p.interaxial;
        header.hit_px = p.hit_px.value_or(0);  // a pose without principal points: no shift
    }
    if (sr.given) {
        Rig typed = sr.rig;
        if (sr.convergence) typed.hit_px = typed.hit_for_convergence(cam, *sr.convergence);
        if (p.interaxial)
            check_typed_rig(shot, k, frame, cam, typed, header, p.focal_px.value_or(cam.focal_px),
                            p, out);
        out.rig_sources.push_back("shot");
        return typed;
    }
    if (!p.interaxial)
        throw Error(rig_path(shot, k),
                    "gives no interaxial, convergence or hit_px, and " + frame_text(frame) + " (" +
                        files_of(cameras, k) +
                        ") carry no camera to take them from (worldToCamera, cameraTransform, "
                        "nuke/camera/matrix, multirig:interaxial)");
    out.rig_sources.push_back(p.pose_source +
                              (p.hit_px && !p.lens_source.empty() ? "; " + p.lens_source : ""));
    return header;
}

// One camera, one rig centre (design.md 2): every pair against the camera and rig 0's pair.
void check_shared_camera(const Shot& shot, size_t k, const Camera& cam, const EyePair& p,
                         const EyePair& p0, const std::string& where, FrameRigs& out) {
    if (p.focal_px && relative(*p.focal_px, cam.focal_px) > 1e-5)
        disagree(shot, where,
                 "focal length " + format_number(*p.focal_px) + " px (" + p.lens_source +
                     ") differs from the camera's " + format_number(cam.focal_px) +
                     " px (every rig must share it)",
                 out);
    if (p.cx && std::abs(*p.cx - cam.cx) > 0.01)
        disagree(shot, where,
                 "principal point x " + format_number(*p.cx) + " px (" + p.lens_source +
                     ") differs from the camera's " + format_number(cam.cx) + " px",
                 out);
    if (p.cy && std::abs(*p.cy - cam.cy) > 0.01)
        disagree(shot, where,
                 "principal point y " + format_number(*p.cy) + " px (" + p.lens_source +
                     ") differs from the camera's " + format_number(cam.cy) + " px",
                 out);
    if (k == 0 || !p.view || !p0.view) return;
    const double turn = angle_degrees(*p.view, *p0.view);
    if (turn > kParallelDegrees)
        throw Error(where, "looks " + format_number(turn) + " degrees away from rig 0 (" +
                               p.pose_source + "; every rig must share the viewing direction)");
    const double apart = (*p.centre - *p0.centre).length();
    if (apart > 1e-3 * std::max(*p.interaxial, *p0.interaxial))
        throw Error(where, "its centre is " + format_number(apart) + " from rig 0's (" +
                               p.pose_source + "; every rig must share the rig centre)");
}

}  // namespace

json FrameRigs::to_json() const {
    json rig_list = json::array();
    for (size_t k = 0; k < rigs.size(); ++k) {
        const double zc = rigs[k].convergence(camera);
        rig_list.push_back({{"name", rigs[k].name},
                            {"interaxial", rigs[k].interaxial},
                            {"hit_px", rigs[k].hit_px},
                            {"convergence", std::isfinite(zc) ? json(zc) : json(nullptr)},
                            {"source", k < rig_sources.size() ? rig_sources[k] : ""}});
    }
    json blend_list = json::array();
    for (const BlendSettings& b : blends) blend_list.push_back(blend_settings_json(b));
    return {{"frame", frame},
            {"camera",
             {{"width", camera.width},
              {"height", camera.height},
              {"focal_px", camera.focal_px},
              {"cx", camera.cx},
              {"cy", camera.cy},
              {"source", camera_source}}},
            {"rigs", rig_list},
            {"blends", blend_list}};
}

RenderCameras read_render_cameras(const Shot& shot, int frame) {
    RenderCameras out(shot.rigs.size());
    for (size_t k = 0; k < shot.rigs.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            const auto reader =
                open_render(shot, shot.rigs[k].eyes[e], 0, eye_at(e), frame, size_t(1) << 20);
            out[k][size_t(e)] = read_header_camera(reader->header(), reader->path());
        }
    return out;
}

FrameRigs resolve_frame_rigs(const Shot& still, int frame, const RenderCameras& cameras) {
    const Shot shot = shot_values_at(still, frame);
    FrameRigs out;
    out.blends = shot.blends;
    out.frame = frame;
    std::vector<EyePair> pairs;
    for (size_t k = 0; k < shot.rigs.size(); ++k)
        pairs.push_back(read_eye_pair(cameras[k][0], cameras[k][1],
                                      rig_path(shot, k) + " (" + shot.rigs[k].rig.name +
                                          "), frame " + std::to_string(frame)));
    out.camera = frame_camera(shot, frame, cameras, pairs[0], out);
    for (size_t k = 0; k < shot.rigs.size(); ++k) {
        const std::string where = rig_path(shot, k) + " (" + shot.rigs[k].rig.name +
                                  "), frame " + std::to_string(frame);
        check_shared_camera(shot, k, out.camera, pairs[k], pairs[0], where, out);
        out.rigs.push_back(frame_rig(shot, k, frame, out.camera, cameras, pairs[k], out));
    }
    return out;
}

FrameRigs resolve_frame_rigs(const Shot& shot, int frame) {
    return resolve_frame_rigs(shot, frame, read_render_cameras(shot, frame));
}

Shot shot_at_frame(const Shot& shot, const FrameRigs& rigs) {
    Shot s = shot;
    s.camera = rigs.camera;
    for (size_t k = 0; k < s.rigs.size(); ++k) s.rigs[k].rig = rigs.rigs.at(k);
    s.blends = rigs.blends;
    return s;
}

std::vector<std::string> validate_shot_frames(const Shot& shot, const std::vector<int>& frames,
                                              bool allow_inconsistent) {
    std::vector<std::string> warnings;
    const auto add = [&](const std::vector<std::string>& more) {
        for (const std::string& w : more)
            if (std::find(warnings.begin(), warnings.end(), w) == warnings.end())
                warnings.push_back(w);
    };
    for (int frame : frames) {
        const FrameRigs fr = resolve_frame_rigs(shot, frame);
        add(fr.warnings);
        try {
            add(validate_blends(fr.camera, fr.rigs, fr.blends, allow_inconsistent,
                                shot.file + ":"));
        } catch (const Error& e) {
            rethrow_at_frame(e, frame);
        }
    }
    return warnings;
}

}  // namespace multirig
