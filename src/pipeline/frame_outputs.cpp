#include "multirig/pipeline/frame_outputs.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <ImfHeader.h>

#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/io/exr_writer.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/stereo_preview.h"
#include "multirig/pipeline/stereo_qc.h"

namespace multirig {

namespace {

// The camera of the composite's eye `e`: rig 0's (the composite follows its straight rays up to
// the first blend), in the rig centre's frame (design.md 2), unless the render passed on
// carries its own, which is copied as the renderer wrote it.
ExrCamera eye_camera(const Shot& shot, Eye e) {
    const Camera& cam = shot_camera(shot);
    const Rig& rig = shot.rigs.at(0).rig;
    return pinhole_exr_camera({rig.camera_x(e), 0, 0}, cam.focal_px,
                              cam.cx + sign(e) * rig.hit_px / 2, cam.cy, cam.width, cam.height);
}

// A single eye's file passes on its render's header, camera included; one made here otherwise.
// A stereo file's parts get each eye's.
void add_cameras(const Shot& shot, const std::array<const Imf::Header*, 2>& pass_on,
                 const std::string& eye, ExrAttributes& a) {
    for (int e = 0; e < 2; ++e) {
        const Eye which = eye_at(e);
        if (!eye.empty() && eye != to_string(which)) continue;
        const Imf::Header* h = pass_on[size_t(e)];
        if (!eye.empty() && h && h->find("worldToCamera") != h->end()) return;
        std::optional<ExrCamera> c = h ? exr_camera_of(*h) : std::nullopt;
        if (!c) c = eye_camera(shot, which);
        if (eye.empty())
            a.view_cameras[to_string(which)] = *c;
        else
            a.camera = *c;
    }
}

ExrAttributes output_attributes(const Shot& shot, const std::array<const Imf::Header*, 2>& headers,
                                const std::string& eye, const FloatingWidths* window) {
    ExrAttributes a;
    a.pass_on = headers[eye == "right" ? 1 : 0];
    a.strings["multirig:version"] = MULTIRIG_VERSION;
    a.strings["multirig:shot"] = shot.file;
    if (!eye.empty()) a.strings["multirig:eye"] = eye;
    a.numbers["multirig:focal_px"] = shot_camera(shot).focal_px;
    a.numbers["multirig:cx"] = shot_camera(shot).cx;
    a.numbers["multirig:cy"] = shot_camera(shot).cy;
    add_cameras(shot, headers, eye, a);
    for (size_t k = 0; k < shot.rigs.size(); ++k) {
        const Rig& rig = shot.rigs[k].rig;
        std::string p = "multirig:rig" + std::to_string(k) + ".";
        a.strings[p + "name"] = rig.name;
        a.numbers[p + "interaxial"] = rig.interaxial;
        a.numbers[p + "hit_px"] = rig.hit_px;
    }
    for (size_t m = 0; m < shot.blends.size(); ++m) {
        const std::string p = "multirig:blend" + std::to_string(m) + ".";
        for (const BlendKey& k : blend_keys()) {
            const nlohmann::json v = k.value(shot.blends[m]);
            if (v.is_number())
                a.numbers[p + k.name] = v.get<double>();
            else
                a.strings[p + k.name] = blend_value_text(v);
        }
    }
    // The stereo QC: the limits now, the figures once the frame is composited (finish()).
    a.strings["multirig:qc.limits"] = shot.qc.to_string();
    for (const std::string& n : FrameQc::header_number_names()) a.numbers[n] = QcLimits::kNone;
    if (window) {
        a.strings["multirig:floating_window"] = shot.output.floating_window.to_string();
        a.numbers["multirig:masked_left_px"] = window->left_px;
        a.numbers["multirig:masked_right_px"] = window->right_px;
    } else {
        a.strings["multirig:floating_window"] = "not applied: the deep output is left as it is";
    }
    return a;
}

}  // namespace

FrameOutputs::FrameOutputs(const OutputPlan& plan, const Shot& shot, const FrameChannels& channels,
                           const std::array<const Imf::Header*, 2>& pass_on,
                           const DisplayTransform& transform, int threads, FloatingWidths window) {
    const Bounds display{0, 0, shot_camera(shot).width, shot_camera(shot).height};
    for (size_t e = 0; e < 2; ++e) {
        if (plan.flat[e].empty()) continue;
        const std::string eye = to_string(eye_at(int(e)));
        flat_[e] = std::make_unique<FlatExrWriter>(
            plan.flat[e], display, display, channels.flat,
            output_attributes(shot, pass_on, eye, &window), threads);
        if (!plan.deep[e].empty())
            deep_[e] = std::make_unique<DeepExrWriter>(
                plan.deep[e], display, display, channels.deep,
                output_attributes(shot, pass_on, eye, nullptr), true);
    }
    if (!plan.stereo.empty())
        stereo_ =
            std::make_unique<MultiViewExrWriter>(plan.stereo, display, display, channels.flat,
                                                 output_attributes(shot, pass_on, "", &window));
    if (!plan.preview.empty())
        preview_ = std::make_unique<StereoPreviewWriter>(plan.preview, display.width(),
                                                         display.height(), transform, threads);
}

FrameOutputs::~FrameOutputs() = default;

void FrameOutputs::write_block(const std::array<Compositor::EyeRows, 2>& out, int threads) {
    parallel_rows(0, 6, threads, [&](int task) {
        const size_t e = size_t(task % 2);
        switch (task) {
            case 0:
            case 1:
                if (flat_[e]) flat_[e]->write_rows(out[e].flat);
                break;
            case 2:
            case 3:
                // The cast ray's samples are sorted; where both rigs' volumes overlap in a
                // blend they are not yet tidy, and the file says TIDY: make them so.
                if (deep_[e] && out[e].deep) {
                    const DeepRows& d = *out[e].deep;
                    if (is_tidy(d))
                        deep_[e]->write_rows(d);
                    else
                        deep_[e]->write_rows(make_tidy(d, 1));
                }
                break;
            case 4:
                if (stereo_) stereo_->write_rows(out[0].flat, out[1].flat);
                break;
            case 5:
                if (preview_) preview_->write_rows(out[0].flat, out[1].flat);
                break;
        }
    });
}

void FrameOutputs::finish(const std::map<std::string, double>& qc) {
    for (size_t e = 0; e < 2; ++e) {
        if (flat_[e]) flat_[e]->close();
        if (deep_[e]) deep_[e]->close();
    }
    if (stereo_) stereo_->close();
    if (preview_) preview_->close();
    for (size_t e = 0; e < 2; ++e) {
        if (flat_[e]) flat_[e]->patch_doubles(qc);
        if (deep_[e]) deep_[e]->patch_doubles(qc);
    }
    if (stereo_) stereo_->patch_doubles(qc);
    for (size_t e = 0; e < 2; ++e) {
        if (flat_[e]) flat_[e]->finish();
        if (deep_[e]) deep_[e]->finish();
    }
    if (stereo_) stereo_->finish();
    if (preview_) preview_->finish();
}

}  // namespace multirig
