#include "multirig/render/render_job.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <span>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/io/output_file.h"

namespace multirig {
namespace fs = std::filesystem;
namespace {

double since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void check_rig_file_names(const RigSet& rigs, const std::string& where) {
    for (size_t k = 0; k < rigs.rigs.size(); ++k) {
        const std::string& n = rigs.rigs[k].name;
        // A control character too: a NUL cut "x\0y" to "x", both eyes' files one.
        if (holds_control_character(n) || n.find_first_of("/\\") != std::string::npos ||
            n == "." || n == ".." || n[0] == '.')
            throw Error(json_path(where, "rigs[" + std::to_string(k) + "].name"),
                        echoed(n) + " cannot be used in a file name");
    }
}

std::string deep_file_name(const Rig& rig, bool multiview, Eye eye) {
    return multiview ? rig.name + ".exr" : rig.name + "." + to_string(eye) + ".exr";
}

// eye: nullptr for a multi-view file (both eyes).
ExrAttributes deep_render_attributes(const DeepRenderFilesOptions& o, const Camera& cam,
                                     const Rig& rig, const char* eye) {
    ExrAttributes a;
    a.strings["multirig:version"] = MULTIRIG_VERSION;
    a.strings["multirig:scene"] = o.scene_label;
    a.strings["multirig:rig"] = rig.name;
    if (eye) a.strings["multirig:eye"] = eye;
    a.strings["multirig:seed"] = std::to_string(o.render.seed);
    a.numbers["multirig:focal_px"] = cam.focal_px;
    a.numbers["multirig:cx"] = cam.cx;
    a.numbers["multirig:cy"] = cam.cy;
    a.numbers["multirig:interaxial"] = rig.interaxial;
    a.numbers["multirig:hit_px"] = rig.hit_px;
    const double zc = rig.convergence(cam);
    if (o.convergence_attribute && std::isfinite(zc)) a.numbers["multirig:convergence"] = zc;
    a.numbers["multirig:spp"] = o.render.spp;
    // The standard attributes, per eye, so that any reader finds the camera (header_camera.h).
    for (Eye e : {Eye::Left, Eye::Right}) {
        const ExrCamera c = pinhole_exr_camera(o.rig_centre + Imath::V3d(rig.camera_x(e), 0, 0),
                                               cam.focal_px,
                                               cam.cx + sign(e) * rig.hit_px / 2, cam.cy,
                                               cam.width, cam.height);
        if (!eye)
            a.view_cameras[to_string(e)] = c;
        else if (std::string(eye) == to_string(e))
            a.camera = c;
    }
    // Only a clipped render records its planes: an unclipped one stays byte for byte what earlier
    // versions wrote.
    if (o.render.clip.clips()) {
        a.numbers["multirig:near"] = o.render.clip.near;
        a.numbers["multirig:far"] = o.render.clip.far;
    }
    return a;
}

// One deep file of rig t.rig: the eyes in t.eyes (both, as parts 0 and 1, for a multi-view file),
// with the rig's clipping planes.
RenderedFile render_deep_file(const Scene& scene, const RigSet& rigs, const DeepRenderTarget& t,
                              DeepRenderFilesOptions o) {
    const auto t0 = std::chrono::steady_clock::now();
    const Camera& cam = rigs.camera;
    const Rig& rig = rigs.rigs.at(t.rig);
    const std::vector<Eye>& eyes = t.eyes;
    const bool multiview = eyes.size() == 2;
    o.render.clip = rigs.clip(t.rig);
    RenderedFile file;
    file.name = t.name;
    file.path = t.path;
    if (o.progress.started) o.progress.started(file.name);
    const ExrAttributes attr =
        deep_render_attributes(o, cam, rig, multiview ? nullptr : to_string(eyes[0]));
    const Bounds frame{0, 0, cam.width, cam.height};
    const auto channels = deep_render_channels(scene);
    std::unique_ptr<DeepExrWriter> writer;
    if (multiview)
        writer = std::make_unique<DeepExrWriter>(
            file.path, frame, std::vector<ExrView>{{"left", frame}, {"right", frame}}, channels,
            attr, true);
    else
        writer = std::make_unique<DeepExrWriter>(file.path, frame, frame, channels, attr, true);
    for (int y = 0; y < cam.height; y += kRenderBlockRows) {
        check_cancel(o.cancel);
        const Bounds block{0, y, cam.width, std::min(cam.height, y + kRenderBlockRows)};
        for (size_t part = 0; part < eyes.size(); ++part) {
            DeepRows rows = render_deep(scene, cam, rig, eyes[part], block, o.render);
            file.samples += rows.total_samples();
            writer->write_rows(rows, part);
        }
    }
    writer->finish();
    file.seconds = since(t0);
    if (o.progress.written) o.progress.written(file);
    return file;
}

}  // namespace

std::vector<std::string> deep_render_file_names(const RigSet& rigs, bool multiview) {
    std::vector<std::string> names;
    for (const Rig& rig : rigs.rigs) {
        if (multiview)
            names.push_back(deep_file_name(rig, true, Eye::Left));
        else
            for (int e = 0; e < 2; ++e) names.push_back(deep_file_name(rig, false, eye_at(e)));
    }
    return names;
}

std::vector<RenderedFile> render_deep_files(const Scene& scene, const RigSet& rigs,
                                            const fs::path& dir,
                                            const DeepRenderFilesOptions& options) {
    check_rig_file_names(rigs, options.rigs_where);
    std::vector<DeepRenderTarget> targets;
    for (size_t k = 0; k < rigs.rigs.size(); ++k) {
        std::vector<std::vector<Eye>> files;
        if (options.multiview)
            files.push_back({Eye::Left, Eye::Right});
        else
            files = {{Eye::Left}, {Eye::Right}};
        for (auto& eyes : files) {
            const std::string name = deep_file_name(rigs.rigs[k], eyes.size() == 2, eyes[0]);
            DeepRenderTarget t{k, eyes, name, (dir / name).string()};
            targets.push_back(std::move(t));
        }
    }
    make_output_folder(dir);
    return render_deep_targets(scene, rigs, targets, options);
}

std::vector<RenderedFile> render_deep_targets(const Scene& scene, const RigSet& rigs,
                                              const std::vector<DeepRenderTarget>& targets,
                                              const DeepRenderFilesOptions& options) {
    std::vector<RenderedFile> files;
    for (const DeepRenderTarget& t : targets)
        files.push_back(render_deep_file(scene, rigs, t, options));
    return files;
}

TruthFiles render_truth_files(const Scene& scene, const Camera& camera,
                              const std::vector<Rig>& rigs,
                              const std::vector<BlendSettings>& blends, const fs::path& dir,
                              const TruthFilesOptions& options) {
    make_output_folder(dir);
    const Bounds frame{0, 0, camera.width, camera.height};
    TruthFiles out;
    for (int e = 0; e < 2; ++e) {
        const auto t0 = std::chrono::steady_clock::now();
        const Eye eye = eye_at(e);
        RenderedFile file;
        file.name = "truth." + std::string(to_string(eye)) + ".exr";
        file.path = (dir / file.name).string();
        if (options.progress.started) options.progress.started(file.name);
        check_cancel(options.cancel);
        out.eyes[e] = render_curved(scene, camera, rigs, blends, eye, frame, options.render);
        check_cancel(options.cancel);
        ExrAttributes a = options.attributes;
        a.strings["multirig:version"] = MULTIRIG_VERSION;
        a.strings["multirig:eye"] = to_string(eye);
        a.numbers["multirig:focal_px"] = camera.focal_px;
        a.numbers["multirig:spp"] = options.render.spp;
        write_flat_exr(file.path, out.eyes[e], a);
        file.seconds = since(t0);
        if (options.progress.written) options.progress.written(file);
        out.files.push_back(file);
    }
    return out;
}

}  // namespace multirig
