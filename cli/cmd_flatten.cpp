// multirig flatten IN [IN ...] -o OUT [--view left|right|all] [--max-memory SIZE] [--threads N]
//
// Merges the inputs as render passes of one camera (deep merge, tidy) and flattens them
// (front-to-back "over"), streaming blocks of rows so that memory follows the width, not the
// height. OUT by extension: .exr (flat EXR, ZIP, the first input's attributes passed on plus
// multirig:version; multi-view when the inputs are multi-view and --view is all, the default for
// .exr) or .png (8-bit sRGB RGBA preview of the display window, one view).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/exr_writer.h"
#include "multirig/deep/flatten.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/io/png_writer.h"

namespace multirig::cli {
namespace {

struct FlattenArgs {
    std::vector<std::string> inputs;
    std::string output;
    std::string view;  // "", "left", "right", "all" (or any view name)
    std::string max_memory = "4G";
    int threads = 0;
    int block_rows = 64;
};

/// The inputs read for one view.
struct ViewInputs {
    std::string view;
    std::vector<std::unique_ptr<DeepExrReader>> readers;
    Bounds data_window;  // union over the inputs
};

ViewInputs open_view(const FlattenArgs& a, const std::string& view, size_t max_memory) {
    ViewInputs vi;
    vi.view = view;
    for (const auto& path : a.inputs) {
        ReadOptions o;
        o.view = view;
        o.max_memory = max_memory;
        o.threads = a.threads;
        vi.readers.push_back(std::make_unique<DeepExrReader>(path, o));
        vi.data_window = vi.data_window.unite(vi.readers.back()->data_window());
    }
    return vi;
}

/// Reads the rows [y0, y1) of every input over `columns`, merges them and flattens into `block`.
void flatten_block(ViewInputs& vi, const FlattenArgs& a, int y0, int y1, FlatImage& block,
                   FlattenStats& stats, ReadReport* reports) {
    const Bounds region{block.data_window.x0, y0, block.data_window.x1, y1};
    std::vector<DeepRows> rows;
    rows.reserve(vi.readers.size());
    for (size_t k = 0; k < vi.readers.size(); ++k)
        rows.push_back(vi.readers[k]->read(region, &reports[k]));
    std::vector<const DeepRows*> ptrs;
    for (const auto& r : rows) ptrs.push_back(&r);
    DeepRows merged;
    try {
        // The concatenation (OpenEXR's merge); flatten_into makes each pixel tidy on the fly,
        // which equals flattening merge_passes()'s tidy image (flatten_test) at a third the cost.
        merged = concatenate_passes(ptrs, a.threads);
    } catch (const Error& e) {
        // merge_passes names passes by index; the user knows them by file name.
        const std::string& w = e.where();
        if (w.rfind("pass ", 0) == 0) {
            size_t k = std::stoul(w.substr(5));
            if (k < a.inputs.size()) throw Error(a.inputs[k], e.problem());
        }
        throw;
    }
    rows.clear();
    // A block of rows with no samples at all still needs its pixels written (A = 0, Z = inf).
    flatten_into(merged, block, &stats, a.threads);
}

std::vector<ChannelSpec> output_channels(const ViewInputs& vi) {
    // The channel union of merge_passes, from the readers' channel lists (no pixels read).
    std::vector<DeepRows> empty(vi.readers.size());
    std::vector<const DeepRows*> ptrs;
    for (size_t k = 0; k < vi.readers.size(); ++k) {
        for (const auto& spec : vi.readers[k]->channels())
            empty[k].channels.push_back(DeepChannel{spec, {}, {}});
        ptrs.push_back(&empty[k]);
    }
    return flat_channel_specs(concatenate_passes(ptrs, 1));
}

void run(const FlattenArgs& args) {
    FlattenArgs a = args;
    a.threads = use_threads(args.threads);
    const size_t max_memory = parse_byte_size(a.max_memory, "--max-memory");
    if (a.block_rows < 1) throw Error("--block-rows", "must be at least 1");
    std::string ext = std::filesystem::path(a.output).extension().string();
    for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".exr" && ext != ".png")
        throw Error(a.output, "output must end in .exr (flat EXR) or .png (preview)");

    // Which views: the first input decides whether there are any.
    std::vector<std::string> file_views = DeepExrReader(a.inputs[0], {}).views();
    std::vector<std::string> views;
    if (a.view == "all" || (a.view.empty() && ext == ".exr" && file_views.size() > 1)) {
        if (file_views.size() < 2)
            throw Error(a.inputs[0], "--view all needs a multi-view input; this file has " +
                                         std::string(file_views.empty() ? "no views" : "one view"));
        if (ext == ".png")
            throw Error(a.output, "a PNG preview holds one view; pass --view " + file_views[0]);
        auto has = [&](const char* v) {
            return std::find(file_views.begin(), file_views.end(), v) != file_views.end();
        };
        if (!(has("left") && has("right")))
            throw Error(a.inputs[0], "--view all writes the views left and right, which this "
                                     "file does not both have");
        views = {"left", "right"};
    } else {
        views = {a.view};  // "" = the file's default view
    }

    std::vector<ViewInputs> vis;
    for (const auto& v : views) vis.push_back(open_view(a, v, max_memory));
    const Bounds display = vis[0].readers[0]->display_window();
    Bounds data_window;
    for (auto& vi : vis)
        for (size_t k = 0; k < vi.readers.size(); ++k) {
            if (vi.readers[k]->display_window() != display)
                throw Error(a.inputs[k], "display window " +
                                             vi.readers[k]->display_window().to_string() +
                                             " differs from " + a.inputs[0] + "'s " +
                                             display.to_string());
            data_window = data_window.unite(vi.data_window);
        }
    const std::vector<ChannelSpec> channels = output_channels(vis[0]);
    for (size_t v = 1; v < vis.size(); ++v)
        if (output_channels(vis[v]) != channels)
            throw Error(a.inputs[0], "views " + views[0] + " and " + views[v] +
                                         " have different channels");

    ExrAttributes attrs;
    attrs.pass_on = &vis[0].readers[0]->header();
    attrs.strings["multirig:version"] = MULTIRIG_VERSION;

    FlattenStats stats;
    std::vector<std::vector<ReadReport>> reports(vis.size(),
                                                 std::vector<ReadReport>(a.inputs.size()));
    auto block_of = [&](int y0, int y1) {
        return make_flat_image(display, Bounds{data_window.x0, y0, data_window.x1, y1}, channels);
    };

    if (ext == ".png") {
        // A preview of the display window; pixels outside the data window are transparent.
        const int W = display.width();
        PngWriter png(a.output, W, display.height(), /*keep_alpha=*/true);
        const size_t w = static_cast<size_t>(W);
        std::vector<float> r(w), g(w), b(w), al(w);
        for (int y0 = display.y0; y0 < display.y1; y0 += a.block_rows) {
            const int y1 = std::min(display.y1, y0 + a.block_rows);
            const int ry0 = std::clamp(y0, data_window.y0, data_window.y1);
            const int ry1 = std::clamp(y1, data_window.y0, data_window.y1);
            FlatImage block = block_of(ry0, ry1);
            if (ry1 > ry0 && !data_window.empty())
                flatten_block(vis[0], a, ry0, ry1, block, stats, reports[0].data());
            const int R = block.find("R"), G = block.find("G"), B = block.find("B"),
                      A = block.find("A");
            for (int y = y0; y < y1; ++y) {
                std::fill(r.begin(), r.end(), 0.0f), std::fill(g.begin(), g.end(), 0.0f);
                std::fill(b.begin(), b.end(), 0.0f), std::fill(al.begin(), al.end(), 0.0f);
                if (y >= ry0 && y < ry1)
                    for (int x = std::max(display.x0, data_window.x0);
                         x < std::min(display.x1, data_window.x1); ++x) {
                        size_t i = size_t(x - display.x0);
                        float rv = R >= 0 ? block.at(R, x, y) : 0.0f;
                        r[i] = rv;
                        g[i] = G >= 0 ? block.at(G, x, y) : rv;
                        b[i] = B >= 0 ? block.at(B, x, y) : rv;
                        al[i] = block.at(A, x, y);
                    }
                png.write_row(r.data(), g.data(), b.data(), al.data());
            }
        }
        png.finish();
    } else if (vis.size() == 1) {
        FlatExrWriter w(a.output, display, data_window, channels, attrs);
        for (int y0 = data_window.y0; y0 < data_window.y1; y0 += a.block_rows) {
            const int y1 = std::min(data_window.y1, y0 + a.block_rows);
            FlatImage block = block_of(y0, y1);
            flatten_block(vis[0], a, y0, y1, block, stats, reports[0].data());
            w.write_rows(block);
        }
        w.finish();
    } else {
        MultiViewExrWriter w(a.output, display, data_window, channels, attrs);
        for (int y0 = data_window.y0; y0 < data_window.y1; y0 += a.block_rows) {
            const int y1 = std::min(data_window.y1, y0 + a.block_rows);
            FlatImage left = block_of(y0, y1), right = block_of(y0, y1);
            flatten_block(vis[0], a, y0, y1, left, stats, reports[0].data());
            flatten_block(vis[1], a, y0, y1, right, stats, reports[1].data());
            w.write_rows(left, right);
        }
        w.finish();
    }

    for (auto& per_view : reports)
        for (size_t k = 0; k < per_view.size(); ++k)
            if (per_view[k].any_fix()) warn(a.inputs[k] + ": " + per_view[k].to_string());
    if (stats.dropped_uint) warn("uint channels (ids) are not part of flat output; dropped");
}

void setup(CLI::App& app) {
    auto a = std::make_shared<FlattenArgs>();
    auto* cmd = app.add_subcommand(
        "flatten", "Merge deep images (render passes) and flatten them to a flat EXR or PNG");
    cmd->add_option("inputs", a->inputs, "deep EXR files (passes of one camera)")->required();
    cmd->add_option("-o,--output", a->output, "output: .exr (flat) or .png (preview)")->required();
    cmd->add_option("--view", a->view,
                    "view of multi-view inputs: left, right or all (default: all for .exr, the "
                    "first view for .png)");
    cmd->add_option("--max-memory", a->max_memory, "cap on the samples one read holds (e.g. 2G)")
        ->capture_default_str();
    cmd->add_option("--threads", a->threads, "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)")->capture_default_str();
    cmd->add_option("--block-rows", a->block_rows, "rows read and flattened at a time")
        ->capture_default_str();
    cmd->callback([a] { run(*a); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(flatten, setup);

}  // namespace multirig::cli
