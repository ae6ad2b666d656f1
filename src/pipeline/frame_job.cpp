#include "multirig/pipeline/frame_job.h"

#include <ImfHeader.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>

#include "multirig/pipeline/compositor.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/engines/engine_quadtree.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_writer.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_stamp.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/base/threads.h"
#include "multirig/io/output_file.h"
#include "multirig/io/png_writer.h"

namespace multirig {
namespace fs = std::filesystem;

namespace {

// All passes of one rig eye, opened for the frame.
struct EyeSource {
    std::vector<std::unique_ptr<DeepExrReader>> passes;
};

// `view` is the shot's ("" for files named under left/right); a multi-view file named there is
// read at the eye's own view rather than silently at its first.
std::unique_ptr<DeepExrReader> open_input(const std::string& path, const std::string& view,
                                          const std::string& eye, size_t max_memory) {
    if (!fs::exists(path)) throw Error(path, "missing input (no such file)");
    ReadOptions ro;
    ro.view = view;
    ro.max_memory = max_memory;
    auto reader = std::make_unique<DeepExrReader>(path, ro);
    if (view.empty() && !eye.empty() && !reader->views().empty() && reader->view() != eye) {
        ro.view = eye;
        reader = std::make_unique<DeepExrReader>(path, ro);
    }
    return reader;
}

// Every rig must share the camera's resolution, framing, focal length and square pixels
// (DESIGN.md 2): a render that does not is refused, naming the file and both values.
void check_input_camera(const DeepExrReader& reader, const Camera& cam) {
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
        throw Error(path, "pixel aspect ratio " + std::to_string(aspect) +
                              "; multirig needs square pixels (1)");
    double f = 0;
    if (auto* d = reader.header().findTypedAttribute<Imf::DoubleAttribute>("multirig:focal_px"))
        f = d->value();
    else if (auto* fl = reader.header().findTypedAttribute<Imf::FloatAttribute>("multirig:focal_px"))
        f = fl->value();
    if (f > 0 && std::abs(f - cam.focal_px) > 1e-6 * cam.focal_px)
        throw Error(path, "focal length " + std::to_string(f) + " px (multirig:focal_px) differs "
                          "from the shot camera's " + std::to_string(cam.focal_px) +
                          " px (every rig must share the focal length)");
}

// Distance along the pixel's ray -> planar depth (DESIGN.md 2), at the pixel centre.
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
                rows.channels[size_t(zc)].values[s] = float(rows.channels[size_t(zc)].values[s] * k);
                if (zbc >= 0)
                    rows.channels[size_t(zbc)].values[s] =
                        float(rows.channels[size_t(zbc)].values[s] * k);
            }
        }
    }
}

ExrAttributes output_attributes(const Shot& shot, const Camera& cam, const Imf::Header* pass_on,
                                const std::string& eye) {
    ExrAttributes a;
    a.pass_on = pass_on;
    a.strings["multirig:version"] = MULTIRIG_VERSION;
    a.strings["multirig:shot"] = shot.file;
    if (!eye.empty()) a.strings["multirig:eye"] = eye;
    a.numbers["multirig:focal_px"] = cam.focal_px;
    for (size_t k = 0; k < shot.rigs.size(); ++k) {
        const Rig& rig = shot.rigs[k].rig;
        std::string p = "multirig:rig" + std::to_string(k) + ".";
        a.strings[p + "name"] = rig.name;
        a.numbers[p + "interaxial"] = rig.interaxial;
        a.numbers[p + "hit_px"] = rig.hit_px;
    }
    for (size_t m = 0; m < shot.blends.size(); ++m) {
        const BlendSettings& b = shot.blends[m];
        std::string p = "multirig:blend" + std::to_string(m) + ".";
        a.numbers[p + "start"] = b.start;
        a.numbers[p + "end"] = b.end;
        a.strings[p + "shape"] = to_string(b.shape);
        a.numbers[p + "ratio"] = b.ratio;
        a.numbers[p + "tension"] = b.tension;
        a.strings[p + "alpha"] = to_string(b.alpha);
        a.strings[p + "weights"] = to_string(b.weights);
    }
    return a;
}

// Output folders are made as needed (as a Write node with "create directories" does).
std::string prepare_output(const std::string& path) {
    fs::path parent = fs::path(path).parent_path();
    if (!parent.empty()) make_output_folder(parent);
    return path;
}

std::string with_suffix(const std::string& path, const std::string& suffix) {
    fs::path p(path);
    return (p.parent_path() / (p.stem().string() + suffix + p.extension().string())).string();
}

// Anaglyph (red from the left eye, green and blue from the right) and side-by-side previews.
struct Previews {
    std::unique_ptr<PngWriter> sbs, anaglyph;
    std::vector<float> row[4];

    void write(const std::array<Compositor::EyeRows, 2>& eyes, int W) {
        const FlatImage& L = eyes[0].flat;
        const FlatImage& R = eyes[1].flat;
        int rc = L.find("R"), gc = L.find("G"), bc = L.find("B"), ac = L.find("A");
        auto ch = [&](const FlatImage& img, int c, int x, int y, float fallback) {
            return c < 0 ? fallback : img.at(c, x, y);
        };
        for (auto& r : row) r.assign(size_t(2 * W), 0.0f);
        for (int y = L.data_window.y0; y < L.data_window.y1; ++y) {
            for (int x = 0; x < W; ++x) {
                for (int e = 0; e < 2; ++e) {
                    const FlatImage& img = e == 0 ? L : R;
                    float r = ch(img, rc, x, y, 0);
                    size_t o = size_t(e * W + x);
                    row[0][o] = r;
                    row[1][o] = ch(img, gc, x, y, r);
                    row[2][o] = ch(img, bc, x, y, r);
                    row[3][o] = ch(img, ac, x, y, 1);
                }
            }
            if (sbs) sbs->write_row(row[0].data(), row[1].data(), row[2].data(), row[3].data());
            if (anaglyph) {
                // Premultiplied colour over black is the colour itself; alpha 1 after that.
                std::vector<float> ones(size_t(W), 1.0f);
                anaglyph->write_row(row[0].data(), row[1].data() + W, row[2].data() + W,
                                    ones.data());
            }
        }
    }
};

}  // namespace

FrameResult run_frame_in_arena(const Shot& shot, int frame, const FrameJobOptions& options);

Camera shot_camera(const Shot& shot, int frame) {
    if (shot.camera) return *shot.camera;
    const EyeInputs& in = shot.rigs.at(0).eyes[0];
    std::string path = expand_frame(in.passes.at(0), frame);
    auto reader = open_input(path, in.view, "left", size_t(1) << 20);
    Camera cam;
    Bounds dw = reader->display_window();
    cam.width = dw.width();
    cam.height = dw.height();
    auto* f = reader->header().findTypedAttribute<Imf::DoubleAttribute>("multirig:focal_px");
    auto* ff = reader->header().findTypedAttribute<Imf::FloatAttribute>("multirig:focal_px");
    if (f)
        cam.focal_px = f->value();
    else if (ff)
        cam.focal_px = ff->value();
    else
        throw Error(shot.file + ": camera",
                    "missing, and " + path + " has no multirig:focal_px attribute to take it from");
    cam.cx = cam.width / 2.0;
    cam.cy = cam.height / 2.0;
    return cam;
}

Shot load_shot_with_camera(const std::string& file, int frame) {
    Shot shot = load_shot(file);
    if (shot.camera) return shot;
    Camera cam = shot_camera(shot, frame);
    shot = load_shot(file, cam);
    shot.camera = cam;
    return shot;
}

FrameResult run_frame(const Shot& shot, int frame, const FrameJobOptions& job) {
    // One arena for the whole frame: every parallel_rows of the frame reuses it.
    FrameJobOptions options = job;
    options.threads = resolve_threads(job.threads);
    FrameResult result;
    // The stamp's key is taken before the frame runs: an input changed meanwhile makes it stale.
    const nlohmann::json stamp_key =
        job.stamp ? frame_stamp_key(shot, frame, job) : nlohmann::json();
    in_thread_arena(options.threads, [&] { result = run_frame_in_arena(shot, frame, options); });
    result.stats.threads = options.threads;
    if (job.stamp) write_frame_stamp(shot, result, stamp_key);
    return result;
}

FrameResult run_frame_in_arena(const Shot& shot, int frame, const FrameJobOptions& options) {
    auto t_start = std::chrono::steady_clock::now();
    FrameResult result;
    result.frame = frame;
    const Camera cam = shot_camera(shot, frame);
    const int W = cam.width, H = cam.height;
    const Bounds display{0, 0, W, H};

    // Open every input of the frame first: a missing or damaged file fails before any output.
    std::vector<std::array<EyeSource, 2>> sources(shot.rigs.size());
    for (size_t k = 0; k < shot.rigs.size(); ++k) {
        for (int e = 0; e < 2; ++e) {
            const EyeInputs& in = shot.rigs[k].eyes[e];
            for (const auto& pattern : in.passes) {
                auto reader = open_input(expand_frame(pattern, frame), in.view,
                                         to_string(eye_at(e)), options.max_memory);
                check_input_camera(*reader, cam);
                for (const auto& w : reader->warnings()) result.warnings.push_back(w);
                sources[k][size_t(e)].passes.push_back(std::move(reader));
            }
        }
    }

    // Every output name of the frame; none may be one of the frame's inputs.
    const std::string* flat_names[2] = {&shot.output.left, &shot.output.right};
    std::string flat_path[2], deep_path[2], stereo_path, sbs_path, anaglyph_path;
    for (int e = 0; e < 2; ++e) {
        if (flat_names[e]->empty()) continue;
        flat_path[e] = expand_frame(*flat_names[e], frame);
        result.written.push_back(flat_path[e]);
        if (shot.output.deep) {
            deep_path[e] = with_suffix(flat_path[e], ".deep");
            result.written.push_back(deep_path[e]);
        }
    }
    if (!shot.output.stereo.empty()) {
        stereo_path = expand_frame(shot.output.stereo, frame);
        result.written.push_back(stereo_path);
    }
    if (!shot.output.preview.empty()) {
        std::string prefix = expand_frame(shot.output.preview, frame);
        sbs_path = prefix + ".sbs.png";
        anaglyph_path = prefix + ".anaglyph.png";
        result.written.push_back(sbs_path);
        result.written.push_back(anaglyph_path);
    }
    for (const auto& out : result.written)
        for (const auto& rig : sources)
            for (const auto& eye : rig)
                for (const auto& pass : eye.passes) {
                    std::error_code ec;
                    if (fs::equivalent(out, pass->path(), ec))
                        throw Error(shot.file + ": output",
                                    out + " is also an input; refusing to overwrite it");
                }

    CompositorOptions co;
    co.engine = options.engine.value_or(shot.engine);
    co.quadtree_depth = options.quadtree_depth;
    co.allow_inconsistent = options.allow_inconsistent;
    co.deep_output = shot.output.deep;
    co.parallax_channel = shot.output.parallax;
    co.threads = options.threads;
    std::vector<Rig> rigs;
    for (const auto& r : shot.rigs) rigs.push_back(r.rig);
    Compositor compositor(cam, rigs, shot.blends, co, shot.file + ":");
    for (const auto& w : compositor.warnings()) result.warnings.push_back(w);

    // Output channels from the inputs' channel lists (no samples needed).
    std::vector<DeepRows> shapes(shot.rigs.size() * 2);
    std::vector<std::array<const DeepRows*, 2>> shape_ptrs(shot.rigs.size());
    for (size_t k = 0; k < shot.rigs.size(); ++k) {
        for (int e = 0; e < 2; ++e) {
            DeepRows& s = shapes[k * 2 + size_t(e)];
            for (const auto& pass : sources[k][size_t(e)].passes)
                for (const auto& spec : pass->channels())
                    if (s.find(spec.name) < 0) s.channels.push_back(DeepChannel{spec, {}, {}});
            shape_ptrs[k][size_t(e)] = &s;
        }
    }
    const std::vector<ChannelSpec> channels = compositor.output_channels(shape_ptrs);
    const std::vector<ChannelSpec> deep_channels = compositor.deep_output_channels(shape_ptrs);
    for (const auto& w : compositor.channel_warnings(shape_ptrs)) result.warnings.push_back(w);
    // Each eye passes on its own camera's attributes (rig 0's render of that eye).
    auto pass_on = [&](int e) { return &sources[0][size_t(e)].passes[0]->header(); };

    // Writers (temporary names; renamed at the end).
    std::array<std::unique_ptr<FlatExrWriter>, 2> flat;
    std::array<std::unique_ptr<DeepExrWriter>, 2> deep;
    std::unique_ptr<MultiViewExrWriter> stereo;
    Previews previews;
    for (int e = 0; e < 2; ++e) {
        if (flat_path[e].empty()) continue;
        ExrAttributes attrs = output_attributes(shot, cam, pass_on(e), to_string(eye_at(e)));
        flat[size_t(e)] = std::make_unique<FlatExrWriter>(prepare_output(flat_path[e]), display,
                                                          display, channels, attrs);
        if (!deep_path[e].empty())
            deep[size_t(e)] = std::make_unique<DeepExrWriter>(deep_path[e], display, display,
                                                              deep_channels, attrs, true);
    }
    if (!stereo_path.empty())
        stereo = std::make_unique<MultiViewExrWriter>(prepare_output(stereo_path), display,
                                                      display, channels,
                                                      output_attributes(shot, cam, pass_on(0), ""));
    if (!sbs_path.empty()) {
        previews.sbs = std::make_unique<PngWriter>(prepare_output(sbs_path), 2 * W, H, false);
        previews.anaglyph = std::make_unique<PngWriter>(anaglyph_path, W, H, false);
    }

    // Stream blocks of rows: read -> merge passes -> composite -> write -> free.
    const int block = std::max(1, options.block_rows);
    for (int y0 = 0; y0 < H; y0 += block) {
        int y1 = std::min(H, y0 + block);
        Bounds region{0, y0, W, y1};
        // The cap is checked on the count tables, before any sample of the block is read.
        uint64_t block_samples = 0;
        size_t bytes_per_sample = 0;
        for (auto& rig : sources)
            for (auto& eye : rig)
                for (auto& p : eye.passes) {
                    block_samples += p->sample_count(region);
                    bytes_per_sample = std::max(bytes_per_sample, p->channels().size() * 4);
                }
        const uint64_t block_bytes = block_samples * bytes_per_sample * 2;  // read + merged copy
        if (block_bytes > options.max_memory)
            throw Error(sources[0][0].passes[0]->path(),
                        "rows " + std::to_string(y0) + "-" + std::to_string(y1 - 1) +
                            " of all inputs need " + format_bytes(block_bytes) +
                            ", more than the --max-memory cap of " +
                            format_bytes(options.max_memory));
        // Every rig eye is read, merged and tidied on its own task (its readers are its own);
        // reports are added in input order so that they do not depend on scheduling.
        std::vector<std::array<DeepRows, 2>> rows(shot.rigs.size());
        std::vector<std::array<const DeepRows*, 2>> inputs(shot.rigs.size());
        std::vector<ReadReport> reports(shot.rigs.size() * 2);
        parallel_rows(0, int(reports.size()), options.threads, [&](int task) {
            const size_t k = size_t(task) / 2, e = size_t(task) % 2;
            auto& passes = sources[k][e].passes;
            std::vector<DeepRows> read;
            for (auto& p : passes) read.push_back(p->read(region, &reports[size_t(task)]));
            DeepRows merged;
            if (read.size() == 1) {
                // One pass: sorted on read, but overlapping or coincident samples must follow
                // OpenEXR's rules (DESIGN 3.4) just as merged passes do.
                merged = is_tidy(read[0]) ? std::move(read[0]) : make_tidy(read[0], 1);
            } else {
                std::vector<const DeepRows*> ptrs;
                for (const auto& r : read) ptrs.push_back(&r);
                merged = merge_passes(ptrs, 1);
            }
            if (shot.depth == DepthKind::Radial) radial_to_planar(merged, cam);
            rows[k][e] = std::move(merged);
            inputs[k][e] = &rows[k][e];
        });
        for (const auto& r : reports) result.read.add(r);
        std::array<Compositor::EyeRows, 2> out;
        CompositeStats stats;
        compositor.composite_rows(inputs, y0, y1, out, stats);
        result.stats.add(stats);
        // Each output file is written on its own task (every writer is its own file).
        parallel_rows(0, 6, options.threads, [&](int task) {
            const size_t e = size_t(task % 2);
            switch (task) {
                case 0:
                case 1:
                    if (flat[e]) flat[e]->write_rows(out[e].flat);
                    break;
                case 2:
                case 3:
                    // The cast ray's samples are sorted; where both rigs' volumes overlap in a
                    // blend they are not yet tidy, and the file says TIDY: make them so.
                    if (deep[e] && out[e].deep) {
                        const DeepRows& d = *out[e].deep;
                        if (is_tidy(d))
                            deep[e]->write_rows(d);
                        else
                            deep[e]->write_rows(make_tidy(d, 1));
                    }
                    break;
                case 4:
                    if (stereo) stereo->write_rows(out[0].flat, out[1].flat);
                    break;
                case 5:
                    if (previews.sbs) previews.write(out, W);
                    break;
            }
        });
        if (options.progress) options.progress(y1, H);
    }

    // The quadtree's figures live in the engine (one engine per frame): copy them once.
    fill_quadtree_stats(compositor.engine(), result.stats);

    // Complete every output under its temporary name first, then rename them all into place:
    // a failure while closing one leaves none of the frame's outputs behind.
    for (int e = 0; e < 2; ++e) {
        if (flat[size_t(e)]) flat[size_t(e)]->close();
        if (deep[size_t(e)]) deep[size_t(e)]->close();
    }
    if (stereo) stereo->close();
    if (previews.sbs) previews.sbs->close();
    if (previews.anaglyph) previews.anaglyph->close();
    for (int e = 0; e < 2; ++e) {
        if (flat[size_t(e)]) flat[size_t(e)]->finish();
        if (deep[size_t(e)]) deep[size_t(e)]->finish();
    }
    if (stereo) stereo->finish();
    if (previews.sbs) previews.sbs->finish();
    if (previews.anaglyph) previews.anaglyph->finish();
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    return result;
}

}  // namespace multirig
