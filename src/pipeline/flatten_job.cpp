#include "multirig/pipeline/flatten_job.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <memory>
#include <optional>

#include "multirig/base/error.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/io/exr_writer.h"
#include "multirig/io/output_file.h"
#include "multirig/io/png_writer.h"

namespace multirig {
namespace {

enum class FlatOutput { Exr, Png };

// The output's name obeys the rules of every output (io/output_file.h) and names no input.
FlatOutput output_kind(const std::vector<std::string>& inputs, const std::string& output) {
    check_output_name(output, {".exr", ".png"}, "-o");
    std::vector<NamedFile> in;
    for (const std::string& path : inputs) in.push_back({printable(path), path, path});
    check_distinct_files({{"-o", output, output}}, in);
    std::string ext = std::filesystem::path(output).extension().string();
    for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".exr" ? FlatOutput::Exr : FlatOutput::Png;
}

// The views to write: the first input decides whether there are any.
std::vector<std::string> views_to_write(const std::string& first_input, const std::string& view,
                                        FlatOutput kind, const std::string& output) {
    const std::vector<std::string> file_views = DeepExrReader(first_input, {}).views();
    if (!(view == "all" || (view.empty() && kind == FlatOutput::Exr && file_views.size() > 1)))
        return {view};  // "" = the file's default view
    if (file_views.size() < 2)
        throw Error(first_input, "--view all needs a multi-view input; this file has " +
                                     std::string(file_views.empty() ? "no views" : "one view"));
    if (kind == FlatOutput::Png)
        throw Error(output, "a PNG preview holds one view; pass --view " + file_views[0]);
    auto has = [&](const char* v) {
        return std::find(file_views.begin(), file_views.end(), v) != file_views.end();
    };
    if (!(has("left") && has("right")))
        throw Error(first_input,
                    "--view all writes the views left and right, which this "
                    "file does not both have");
    return {"left", "right"};
}

/// The inputs opened for one view.
struct ViewInputs {
    std::vector<std::unique_ptr<DeepExrReader>> readers;  // [input]
    Bounds data_window;                                   // union over the inputs
};

ViewInputs open_view(const std::vector<std::string>& inputs, const std::string& view,
                     size_t max_memory, int threads) {
    ViewInputs vi;
    for (const auto& path : inputs) {
        ReadOptions o;
        o.view = view;
        o.max_memory = max_memory;
        o.threads = threads;
        vi.readers.push_back(std::make_unique<DeepExrReader>(path, o));
        vi.data_window = vi.data_window.unite(vi.readers.back()->data_window());
    }
    return vi;
}

// The channel union of the merge, from the readers' channel lists (no pixels read).
std::vector<ChannelSpec> output_channels(const ViewInputs& vi) {
    std::vector<DeepRows> empty(vi.readers.size());
    std::vector<const DeepRows*> ptrs;
    for (size_t k = 0; k < vi.readers.size(); ++k) {
        for (const auto& spec : vi.readers[k]->channels())
            empty[k].channels.push_back(DeepChannel{spec, {}, {}});
        ptrs.push_back(&empty[k]);
    }
    return flat_channel_specs(concatenate_passes(ptrs, 1));
}

/// Every view's inputs, opened and checked against each other; flattens blocks of rows.
class FlattenSource {
public:
    FlattenSource(const std::vector<std::string>& inputs, const std::vector<std::string>& views,
                  const FlattenJobOptions& o)
        : inputs_(inputs), threads_(o.threads), reports_(views.size()) {
        for (size_t v = 0; v < views.size(); ++v) {
            views_.push_back(open_view(inputs, views[v], o.max_memory, o.threads));
            reports_[v].resize(inputs.size());
        }
        check_display_windows();
        check_channels(views);
    }

    Bounds display() const { return display_; }
    Bounds data_window() const { return data_window_; }
    const std::vector<ChannelSpec>& channels() const { return channels_; }
    /// The first input's header (its attributes are passed on).
    const Imf::Header& header() const { return views_[0].readers[0]->header(); }

    /// An image for the rows [y0, y1) over the data window's columns, A = 0 and Z = inf.
    FlatImage block(int y0, int y1) const {
        return make_flat_image(display_, Bounds{data_window_.x0, y0, data_window_.x1, y1},
                               channels_);
    }

    /// Reads the rows [y0, y1) from every input of view v, merges them and flattens them into a
    /// block over the data window's columns (a pixel without any sample gets A = 0, Z = inf).
    /// The block is made after the read: a damaged file whose window is far wider than its
    /// chunks hold is refused by the read before a block of that width is allocated.
    FlatImage flatten(size_t v, int y0, int y1) {
        const DeepRows merged = read_merged(v, Bounds{data_window_.x0, y0, data_window_.x1, y1});
        FlatImage out = block(y0, y1);
        flatten_into(merged, out, &stats_, threads_);
        return out;
    }

    FlattenJobResult result() && { return {stats_, std::move(reports_)}; }

private:
    void check_display_windows();
    void check_channels(const std::vector<std::string>& views);
    DeepRows read_merged(size_t v, Bounds region);

    const std::vector<std::string>& inputs_;
    int threads_;
    std::vector<ViewInputs> views_;
    std::vector<std::vector<ReadReport>> reports_;  // [view][input]
    Bounds display_, data_window_;
    std::vector<ChannelSpec> channels_;
    FlattenStats stats_;
};

void FlattenSource::check_display_windows() {
    display_ = views_[0].readers[0]->display_window();
    for (auto& vi : views_)
        for (size_t k = 0; k < vi.readers.size(); ++k) {
            if (vi.readers[k]->display_window() != display_)
                throw Error(inputs_[k],
                            "display window " + vi.readers[k]->display_window().to_string() +
                                " differs from " + inputs_[0] + "'s " + display_.to_string());
            data_window_ = data_window_.unite(vi.data_window);
        }
}

void FlattenSource::check_channels(const std::vector<std::string>& views) {
    channels_ = output_channels(views_[0]);
    for (size_t v = 1; v < views_.size(); ++v)
        if (output_channels(views_[v]) != channels_)
            throw Error(inputs_[0],
                        "views " + views[0] + " and " + views[v] + " have different channels");
}

DeepRows FlattenSource::read_merged(size_t v, Bounds region) {
    ViewInputs& vi = views_[v];
    std::vector<DeepRows> rows;
    rows.reserve(vi.readers.size());
    for (size_t k = 0; k < vi.readers.size(); ++k)
        rows.push_back(vi.readers[k]->read(region, &reports_[v][k]));
    std::vector<const DeepRows*> ptrs;
    for (const auto& r : rows) ptrs.push_back(&r);
    try {
        // The concatenation (OpenEXR's merge); flatten_into makes each pixel tidy on the fly,
        // which equals flattening merge_passes()'s tidy image (flatten_test) at a third the cost.
        return concatenate_passes(ptrs, threads_);
    } catch (const Error& e) {
        // The merge names passes by index; the user knows them by file name.
        const std::string& w = e.where();
        if (w.rfind("pass ", 0) == 0) {
            size_t k = std::stoul(w.substr(5));
            if (k < inputs_.size()) throw Error(inputs_[k], e.problem());
        }
        throw;
    }
}

// One PNG row of the display window from a flattened block (outside its data window: 0).
struct PngRow {
    std::vector<float> r, g, b, a;
    explicit PngRow(size_t w) : r(w), g(w), b(w), a(w) {}
    void fill(const FlatImage& block, int y, Bounds display, Bounds data_window) {
        std::fill(r.begin(), r.end(), 0.0f), std::fill(g.begin(), g.end(), 0.0f);
        std::fill(b.begin(), b.end(), 0.0f), std::fill(a.begin(), a.end(), 0.0f);
        if (y < block.data_window.y0 || y >= block.data_window.y1) return;
        const int R = block.find("R"), G = block.find("G"), B = block.find("B"),
                  A = block.find("A");
        for (int x = std::max(display.x0, data_window.x0); x < std::min(display.x1, data_window.x1);
             ++x) {
            const size_t i = size_t(x - display.x0);
            const float rv = R >= 0 ? block.at(R, x, y) : 0.0f;
            r[i] = rv;
            g[i] = G >= 0 ? block.at(G, x, y) : rv;
            b[i] = B >= 0 ? block.at(B, x, y) : rv;
            a[i] = block.at(A, x, y);
        }
    }
};

// A preview of the display window; pixels outside the data window are transparent.
void write_png_preview(FlattenSource& src, const std::string& output, int block_rows,
                       const CancelFlag* cancel, const DisplayTransform& display) {
    const Bounds frame = src.display(), data_window = src.data_window();
    // Opened after the first block is read: a damaged input is refused for what it is (a window
    // wider than its chunks hold) before its width reaches the PNG's header.
    std::optional<PngWriter> png;
    std::optional<PngRow> row;
    for (int y0 = frame.y0; y0 < frame.y1; y0 += block_rows) {
        check_cancel(cancel);
        const int y1 = std::min(frame.y1, y0 + block_rows);
        const int ry0 = std::clamp(y0, data_window.y0, data_window.y1);
        const int ry1 = std::clamp(y1, data_window.y0, data_window.y1);
        const FlatImage block = ry1 > ry0 && !data_window.empty() ? src.flatten(0, ry0, ry1)
                                                                  : src.block(ry0, ry1);
        if (!png) {
            png.emplace(output, frame.width(), frame.height(), /*keep_alpha=*/true, display);
            row.emplace(size_t(frame.width()));
        }
        for (int y = y0; y < y1; ++y) {
            row->fill(block, y, frame, data_window);
            png->write_row(row->r.data(), row->g.data(), row->b.data(), row->a.data());
        }
    }
    png->finish();
}

void write_flat(FlattenSource& src, const std::string& output, const ExrAttributes& attrs,
                int block_rows, int threads, const CancelFlag* cancel) {
    const Bounds dw = src.data_window();
    FlatExrWriter w(output, src.display(), dw, src.channels(), attrs, threads);
    for (int y0 = dw.y0; y0 < dw.y1; y0 += block_rows) {
        check_cancel(cancel);
        w.write_rows(src.flatten(0, y0, std::min(dw.y1, y0 + block_rows)));
    }
    w.finish();
}

void write_left_right(FlattenSource& src, const std::string& output, const ExrAttributes& attrs,
                      int block_rows, const CancelFlag* cancel) {
    const Bounds dw = src.data_window();
    MultiViewExrWriter w(output, src.display(), dw, src.channels(), attrs);
    for (int y0 = dw.y0; y0 < dw.y1; y0 += block_rows) {
        check_cancel(cancel);
        const int y1 = std::min(dw.y1, y0 + block_rows);
        const FlatImage left = src.flatten(0, y0, y1);
        w.write_rows(left, src.flatten(1, y0, y1));
    }
    w.finish();
}

// The flat blocks obey max_memory as the reads do: a wide image gets fewer rows per block, and
// one whose single row (of every view written) does not fit is refused before it is allocated.
int flat_block_rows(const FlattenSource& src, size_t views, const FlattenJobOptions& o,
                    const std::string& input) {
    const uint64_t row_bytes = uint64_t(src.data_window().width()) * src.channels().size() *
                               sizeof(float) * views;
    if (row_bytes > o.max_memory)
        throw Error(input, "a row of the flat output needs " + format_bytes(row_bytes) +
                               ", more than the --max-memory cap of " + format_bytes(o.max_memory));
    return int(std::min<uint64_t>(uint64_t(o.block_rows), o.max_memory / std::max<uint64_t>(row_bytes, 1)));
}

}  // namespace

FlattenJobResult run_flatten_job(const std::vector<std::string>& inputs, const std::string& output,
                                 const FlattenJobOptions& options) {
    if (inputs.empty()) throw Error("flatten", "give at least one deep image");
    if (options.block_rows < 1) throw Error("--block-rows", "must be at least 1");
    const FlatOutput kind = output_kind(inputs, output);
    const std::vector<std::string> views = views_to_write(inputs[0], options.view, kind, output);
    FlattenSource src(inputs, views, options);
    ExrAttributes attrs;
    attrs.pass_on = &src.header();
    attrs.strings["multirig:version"] = MULTIRIG_VERSION;
    const int block_rows = flat_block_rows(src, views.size(), options, inputs[0]);
    if (kind == FlatOutput::Png)
        write_png_preview(src, output, block_rows, options.cancel, options.display);
    else if (views.size() == 1)
        write_flat(src, output, attrs, block_rows, options.threads, options.cancel);
    else
        write_left_right(src, output, attrs, block_rows, options.cancel);
    return std::move(src).result();
}

}  // namespace multirig
