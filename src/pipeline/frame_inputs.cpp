#include "multirig/pipeline/frame_inputs.h"

#include <ImfHeader.h>

#include <algorithm>
#include <cmath>

#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/deep/deep_sample_rules.h"

namespace multirig {

namespace {

// Distance along the pixel's ray -> planar depth (design.md 2), at the pixel centre.
void radial_to_planar(DeepRows& rows, const Camera& cam) {
    int zc = rows.z_channel(), zbc = rows.zback_channel();
    const Bounds& r = rows.region;
    for (int y = r.y0; y < r.y1; ++y) {
        double dy = y + 0.5 - cam.cy;
        for (int x = r.x0; x < r.x1; ++x) {
            double dx = x + 0.5 - cam.cx;
            double k = cam.focal_px / std::sqrt(cam.focal_px * cam.focal_px + dx * dx + dy * dy);
            size_t p = rows.pixel_index(x, y);
            for (uint64_t s = rows.offsets[p]; s < rows.offsets[p + 1]; ++s) {
                rows.channels[size_t(zc)].values[s] =
                    float(rows.channels[size_t(zc)].values[s] * k);
                if (zbc >= 0)
                    rows.channels[size_t(zbc)].values[s] =
                        float(rows.channels[size_t(zbc)].values[s] * k);
            }
        }
    }
}

// Tidy: one pass is sorted on read, but overlapping or coincident samples must follow OpenEXR's
// rules (design.md 3.4) just as merged passes do.
DeepRows tidy_passes(std::vector<DeepRows>& read) {
    if (read.size() == 1) return is_tidy(read[0]) ? std::move(read[0]) : make_tidy(read[0], 1);
    std::vector<const DeepRows*> ptrs;
    for (const auto& r : read) ptrs.push_back(&r);
    return merge_passes(ptrs, 1);
}

}  // namespace

void check_render_camera(const DeepExrReader& reader, const Camera& cam) {
    const std::string& path = reader.path();
    Bounds dw = reader.display_window();
    if (dw.x0 != 0 || dw.y0 != 0)
        throw Error(path, "display window starts at (" + std::to_string(dw.x0) + ", " +
                              std::to_string(dw.y0) + "); multirig needs it at (0, 0)");
    if (dw.width() != cam.width || dw.height() != cam.height)
        throw Error(path, "display window " + std::to_string(dw.width()) + "x" +
                              std::to_string(dw.height()) + " differs from the shot camera's " +
                              std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                              " (every rig must render the same resolution and framing)");
    float aspect = reader.header().pixelAspectRatio();
    if (std::abs(aspect - 1.0f) > 1e-6f)
        throw Error(path, "pixel aspect ratio " + format_number(aspect) +
                              "; multirig needs square pixels (1)");
    const std::optional<double> f = render_focal_px(reader.header());
    if (f && *f > 0 && std::abs(*f - cam.focal_px) > 1e-6 * cam.focal_px)
        throw Error(path, "focal length " + format_number(*f) +
                              " px (multirig:focal_px) differs from the shot camera's " +
                              format_number(cam.focal_px) +
                              " px (every rig must share the focal length)");
}

std::vector<std::array<const DeepRows*, 2>> RigRows::pointers() const {
    std::vector<std::array<const DeepRows*, 2>> out(rows.size());
    for (size_t k = 0; k < rows.size(); ++k) out[k] = {&rows[k][0], &rows[k][1]};
    return out;
}

FrameInputs::FrameInputs(const Shot& shot, int frame, size_t max_memory, int threads)
    : sources_(shot.rigs.size()), depth_(shot.depth), max_memory_(max_memory) {
    RenderCameras cameras(shot.rigs.size());
    for (size_t k = 0; k < shot.rigs.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            const EyeInputs& in = shot.rigs[k].eyes[e];
            for (size_t p = 0; p < in.passes.size(); ++p) {
                auto reader = open_render(shot, in, p, eye_at(e), frame, max_memory, threads);
                if (p == 0)
                    cameras[k][size_t(e)] = read_header_camera(reader->header(), reader->path());
                for (const auto& w : reader->warnings()) warnings_.push_back(w);
                sources_[k][size_t(e)].passes.push_back(std::move(reader));
            }
        }
    // The headers just read give the frame's camera and rigs: no file is opened twice.
    rigs_ = resolve_frame_rigs(shot, frame, cameras);
    for (const auto& w : rigs_.warnings) warnings_.push_back(w);
    camera_ = rigs_.camera;
    for (const auto& rig : sources_)
        for (const auto& eye : rig)
            for (const auto& reader : eye.passes) check_render_camera(*reader, camera_);
}

const Imf::Header& FrameInputs::header(int eye) const {
    return sources_.at(0)[size_t(eye)].passes.at(0)->header();
}

RigRows FrameInputs::channel_lists() const {
    RigRows out;
    out.rows.resize(sources_.size());
    for (size_t k = 0; k < sources_.size(); ++k)
        for (size_t e = 0; e < 2; ++e) {
            DeepRows& s = out.rows[k][e];
            for (const auto& pass : sources_[k][e].passes)
                for (const auto& spec : pass->channels())
                    if (s.find(spec.name) < 0) s.channels.push_back(DeepChannel{spec, {}, {}});
        }
    return out;
}

void FrameInputs::check_block_memory(Bounds region) {
    uint64_t block_samples = 0;
    size_t bytes_per_sample = 0;
    for (auto& rig : sources_)
        for (auto& eye : rig)
            for (auto& p : eye.passes) {
                block_samples += p->sample_count(region);
                bytes_per_sample = std::max(bytes_per_sample, p->channels().size() * 4);
            }
    const uint64_t block_bytes = block_samples * bytes_per_sample * 2;  // read + merged copy
    if (block_bytes > max_memory_)
        throw Error(sources_[0][0].passes[0]->path(),
                    "rows " + std::to_string(region.y0) + "-" + std::to_string(region.y1 - 1) +
                        " of all inputs need " + format_bytes(block_bytes) +
                        ", more than the --max-memory cap of " + format_bytes(max_memory_));
}

// Read -> tidy -> planar depth, for one rig eye.
DeepRows FrameInputs::read_eye(EyeSource& source, Bounds region, ReadReport& report) const {
    std::vector<DeepRows> read;
    for (auto& p : source.passes) read.push_back(p->read(region, &report));
    DeepRows rows = tidy_passes(read);
    if (depth_ == DepthKind::Radial) radial_to_planar(rows, camera_);
    return rows;
}

RigRows FrameInputs::read_block(int y0, int y1, int threads, ReadReport& report) {
    const Bounds region{0, y0, camera_.width, y1};
    check_block_memory(region);
    // Every rig eye on its own task (its readers are its own); reports are added in input
    // order so that they do not depend on scheduling.
    RigRows block;
    block.rows.resize(sources_.size());
    std::vector<ReadReport> reports(sources_.size() * 2);
    parallel_rows(0, int(reports.size()), threads, [&](int task) {
        const size_t k = size_t(task) / 2, e = size_t(task) % 2;
        block.rows[k][e] = read_eye(sources_[k][e], region, reports[size_t(task)]);
    });
    for (const auto& r : reports) report.add(r);
    return block;
}

}  // namespace multirig
