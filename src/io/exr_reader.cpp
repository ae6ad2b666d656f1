#include "multirig/io/exr_reader.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineInputPart.h>
#include <OpenEXR/ImfDeepTiledInputPart.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfMultiView.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTileDescription.h>
#include <OpenEXR/ImfVersion.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <new>
#include <numeric>

#include "multirig/base/error.h"
#include "multirig/io/exr_box.h"
#include "multirig/io/exr_header_check.h"

namespace fs = std::filesystem;

namespace multirig {

// ---------------------------------------------------------------------------------------------
// Shared helpers

std::string format_bytes(uint64_t bytes) {
    const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
    double v = double(bytes);
    int u = 0;
    while (v >= 1024 && u < 4) {
        v /= 1024;
        ++u;
    }
    char buf[64];
    if (u == 0)
        std::snprintf(buf, sizeof buf, "%llu B", (unsigned long long)bytes);
    else
        std::snprintf(buf, sizeof buf, "%.*f %s", v < 10 ? 2 : 1, v, units[u]);
    return buf;
}

static std::string one_line(std::string s, const std::string& path) {
    // OpenEXR says 'Cannot read image file "<path>". <reason>': the path is already the prefix.
    const std::string quoted = "\"" + path + "\". ";
    if (auto at = s.find(quoted); !path.empty() && at != std::string::npos)
        s = s.substr(at + quoted.size());
    for (char& c : s)
        if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    if (s.size() > 240) s = s.substr(0, 237) + "...";
    return s;
}

void rethrow_exr_error(const std::string& path, const std::string& doing) {
    try {
        throw;
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw Error(path, doing + ": out of memory (damaged file?)");
    } catch (const std::exception& e) {
        std::string msg = one_line(e.what(), path);
        if (msg.find("Early end of file") != std::string::npos) msg = "the file is truncated (" + msg + ")";
        throw Error(path, doing + ": " + msg);
    } catch (...) {
        throw Error(path, doing + ": unknown error");
    }
}

void ReadReport::add(const ReadReport& o) {
    pixels_sorted += o.pixels_sorted;
    nan_z_dropped += o.nan_z_dropped;
    alpha_clamped += o.alpha_clamped;
    zback_fixed += o.zback_fixed;
    samples_read += o.samples_read;
}

std::string ReadReport::to_string() const {
    std::string s;
    auto item = [&](uint64_t n, const char* what) {
        if (!n) return;
        if (!s.empty()) s += ", ";
        s += std::to_string(n) + " " + what;
    };
    item(pixels_sorted, "pixels sorted by depth");
    item(nan_z_dropped, "samples with NaN/infinite Z dropped");
    item(alpha_clamped, "samples with alpha outside [0, 1] clamped");
    item(zback_fixed, "samples with ZBack < Z made point samples");
    return s;
}

// ---------------------------------------------------------------------------------------------

namespace {

bool is_deep_type(const Imf::Header& h) {
    return h.hasType() && (h.type() == Imf::DEEPSCANLINE || h.type() == Imf::DEEPTILE);
}

SampleType sample_type(Imf::PixelType t) {
    switch (t) {
        case Imf::UINT: return SampleType::Uint;
        case Imf::HALF: return SampleType::Half;
        default: return SampleType::Float;
    }
}

// Pixel coordinates beyond this are refused: Bounds uses int and half-open ends must not overflow.
constexpr int kCoordLimit = 1 << 30;

// Offsets a base pointer so that (x, y) addresses element (x - x0, y - y0) of a row-major
// array, as OpenEXR slices expect. Done on integers: the pointer may lie outside the array.
char* slice_base(void* data, int x0, int y0, size_t x_stride, size_t y_stride) {
    auto p = reinterpret_cast<uintptr_t>(data);
    p -= uintptr_t(intptr_t(x0) * intptr_t(x_stride) + intptr_t(y0) * intptr_t(y_stride));
    return reinterpret_cast<char*>(p);
}

}  // namespace

struct DeepExrReader::Impl {
    ReadOptions options;
    std::vector<std::string> warnings;
    std::unique_ptr<Imf::MultiPartInputFile> file;
    int part = -1;
    const Imf::Header* header = nullptr;
    bool tiled = false;
    std::unique_ptr<Imf::DeepScanLineInputPart> scan;
    std::unique_ptr<Imf::DeepTiledInputPart> tile;
    Bounds display, data;
    std::vector<ChannelSpec> specs;
    std::vector<std::string> file_names;  // channel names in the file (view prefix kept)
    int z = -1, zback = -1, alpha = -1;
    std::vector<std::string> views;
    std::string view;
    bool declared_sorted = false;

    // The box of pixels decoded to read `r` (a non-empty subset of the data window) and, for tiles,
    // the tile range.
    struct Box {
        Bounds b;
        int tx0 = 0, tx1 = 0, ty0 = 0, ty1 = 0;
    };
    Box box_for(const Bounds& r) const;
    void read_counts(const Box& box, std::vector<uint32_t>& counts);
    std::string rows_text(const Bounds& b) const {
        return "rows " + std::to_string(b.y0) + "-" + std::to_string(b.y1 - 1);
    }
};

DeepExrReader::Impl::Box DeepExrReader::Impl::box_for(const Bounds& r) const {
    Box box;
    if (!tiled) {
        box.b = {data.x0, r.y0, data.x1, r.y1};
        return box;
    }
    const Imf::TileDescription td = header->tileDescription();
    int64_t tw = td.xSize, th = td.ySize;
    box.tx0 = int((r.x0 - data.x0) / tw);
    box.tx1 = int((r.x1 - 1 - data.x0) / tw);
    box.ty0 = int((r.y0 - data.y0) / th);
    box.ty1 = int((r.y1 - 1 - data.y0) / th);
    box.b.x0 = int(data.x0 + box.tx0 * tw);
    box.b.y0 = int(data.y0 + box.ty0 * th);
    box.b.x1 = int(std::min<int64_t>(data.x1, data.x0 + (box.tx1 + 1) * tw));
    box.b.y1 = int(std::min<int64_t>(data.y1, data.y0 + (box.ty1 + 1) * th));
    return box;
}

void DeepExrReader::Impl::read_counts(const Box& box, std::vector<uint32_t>& counts) {
    const Bounds& b = box.b;
    counts.assign(b.area(), 0);
    Imf::DeepFrameBuffer fb;
    size_t ys = sizeof(uint32_t) * size_t(b.width());
    fb.insertSampleCountSlice(
        Imf::Slice(Imf::UINT, slice_base(counts.data(), b.x0, b.y0, sizeof(uint32_t), ys),
                   sizeof(uint32_t), ys));
    if (tiled) {
        tile->setFrameBuffer(fb);
        tile->readPixelSampleCounts(box.tx0, box.tx1, box.ty0, box.ty1, 0, 0);
    } else {
        scan->setFrameBuffer(fb);
        scan->readPixelSampleCounts(b.y0, b.y1 - 1);
    }
}

DeepExrReader::DeepExrReader(const std::string& path, ReadOptions options)
    : path_(path), impl_(std::make_unique<Impl>()) {
    Impl& m = *impl_;
    m.options = std::move(options);
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path, "no such file");
    if (!fs::is_regular_file(path, ec)) throw Error(path, "not a regular file");
    {
        std::ifstream in(path, std::ios::binary);
        char magic[4] = {0, 0, 0, 0};
        if (!in.read(magic, 4) || !Imf::isImfMagic(magic))
            throw Error(path, "not an OpenEXR file");
    }
    check_exr_headers(path);
    try {
        m.file = std::make_unique<Imf::MultiPartInputFile>(path.c_str(), Imf::globalThreadCount());
    } catch (...) {
        rethrow_exr_error(path, "cannot read");
    }
    const int parts = m.file->parts();
    std::vector<int> deep;
    for (int i = 0; i < parts; ++i)
        if (is_deep_type(m.file->header(i))) deep.push_back(i);
    if (deep.empty()) throw Error(path, "not a deep image (flat OpenEXR file)");

    // Views: parts with a `view` attribute (multi-part convention) ...
    for (int i : deep) {
        const auto& h = m.file->header(i);
        if (h.hasView() && std::find(m.views.begin(), m.views.end(), h.view()) == m.views.end())
            m.views.push_back(h.view());
    }
    const bool part_views = !m.views.empty();

    auto part_label = [&](int i) {
        const auto& h = m.file->header(i);
        return h.hasName() ? "part '" + h.name() + "'" : "part " + std::to_string(i);
    };
    const std::string& want_view = m.options.view;
    if (m.options.part_index >= 0) {
        if (m.options.part_index >= parts)
            throw Error(path, "no part " + std::to_string(m.options.part_index) + " (the file has " +
                                  std::to_string(parts) + ")");
        m.part = m.options.part_index;
    } else if (!m.options.part.empty()) {
        for (int i = 0; i < parts && m.part < 0; ++i) {
            const auto& h = m.file->header(i);
            if (h.hasName() && h.name() == m.options.part) m.part = i;
        }
        if (m.part < 0) throw Error(path, "no part named '" + m.options.part + "'");
    } else if (!want_view.empty() && part_views) {
        for (int i : deep)
            if (m.part < 0 && m.file->header(i).hasView() && m.file->header(i).view() == want_view)
                m.part = i;
    } else {
        m.part = deep.front();
    }
    auto views_text = [&](const std::vector<std::string>& v) {
        std::string s;
        for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
        return s.empty() ? std::string("the file has no views") : "views: " + s;
    };
    if (m.part < 0) throw Error(path, "view '" + want_view + "' not present (" + views_text(m.views) + ")");
    if (m.options.part_index < 0 && m.options.part.empty()) {
        // Passes stored as parts of one file are not merged: say so rather than drop them quietly.
        int ignored = 0;
        for (int i : deep) {
            if (i == m.part) continue;
            const auto& hi = m.file->header(i);
            const auto& hp = m.file->header(m.part);
            bool same_view = (hi.hasView() ? hi.view() : "") == (hp.hasView() ? hp.view() : "");
            if (same_view) ++ignored;
        }
        if (ignored)
            m.warnings.push_back(path + ": reading " + part_label(m.part) + " only; " +
                                 std::to_string(ignored) +
                                 " other deep part(s) of the same view are not read (give each "
                                 "pass as its own file)");
    }
    m.header = &m.file->header(m.part);
    const Imf::Header& h = *m.header;
    if (!is_deep_type(h)) throw Error(path, part_label(m.part) + " is not a deep image");

    // ... or one part holding several views in its channel names (the `multiView` attribute).
    const Imf::StringVector* multi = nullptr;
    if (Imf::hasMultiView(h)) multi = &Imf::multiView(h);
    if (part_views) {
        m.view = h.hasView() ? h.view() : "";
    } else if (multi && !multi->empty()) {
        m.views = *multi;
        m.view = want_view.empty() ? Imf::defaultViewName(*multi) : want_view;
        if (std::find(multi->begin(), multi->end(), m.view) == multi->end())
            throw Error(path, "view '" + want_view + "' not present (" + views_text(*multi) + ")");
    } else if (!want_view.empty()) {
        throw Error(path, "view '" + want_view + "' not present (" + views_text({}) + ")");
    }
    if (!want_view.empty() && part_views && m.view != want_view)
        throw Error(path, part_label(m.part) + " is view '" + m.view + "', not '" + want_view + "'");

    // Windows: refuse coordinates that do not fit half-open int bounds.
    auto check_box = [&](const Imath::Box2i& b, const char* what) {
        if (b.min.x < -kCoordLimit || b.min.y < -kCoordLimit || b.max.x > kCoordLimit ||
            b.max.y > kCoordLimit)
            throw Error(path, std::string("absurd ") + what + " (damaged file?)");
    };
    check_box(h.displayWindow(), "display window");
    check_box(h.dataWindow(), "data window");
    m.display = to_bounds(h.displayWindow());
    m.data = to_bounds(h.dataWindow());
    if (m.data.empty()) m.data = Bounds{};

    // Channels (of the chosen view when the part is multiView).
    Imf::ChannelList list = (multi && !multi->empty())
                                ? Imf::channelsInView(m.view, h.channels(), *multi)
                                : h.channels();
    for (auto it = list.begin(); it != list.end(); ++it) {
        const Imf::Channel& c = it.channel();
        if (c.xSampling != 1 || c.ySampling != 1)
            throw Error(path, "channel " + std::string(it.name()) + " is subsampled (not allowed in deep images)");
        std::string name = it.name();
        m.file_names.push_back(name);
        if (multi && !multi->empty()) name = Imf::removeViewName(name, m.view);
        m.specs.push_back({name, sample_type(c.type)});
    }
    for (size_t c = 0; c < m.specs.size(); ++c) {
        const auto& s = m.specs[c];
        int* slot = s.name == "Z" ? &m.z : s.name == "ZBack" ? &m.zback : s.name == "A" ? &m.alpha : nullptr;
        if (!slot) continue;
        if (s.type == SampleType::Uint)
            throw Error(path, "channel " + s.name + " is unsigned int (must be half or float)");
        *slot = int(c);
    }
    if (m.options.require_z_alpha) {
        if (m.z < 0) throw Error(path, "no Z channel (deep compositing needs depth)" +
                                           (m.view.empty() ? std::string() : " in view '" + m.view + "'"));
        if (m.alpha < 0) throw Error(path, "no A channel (deep compositing needs alpha)" +
                                               (m.view.empty() ? std::string() : " in view '" + m.view + "'"));
    }
    m.declared_sorted = Imf::hasDeepImageState(h) && (Imf::deepImageState(h) == Imf::DIS_SORTED ||
                                                      Imf::deepImageState(h) == Imf::DIS_TIDY);
    m.tiled = h.type() == Imf::DEEPTILE;
    try {
        if (m.tiled) {
            const Imf::TileDescription td = h.tileDescription();
            if (td.xSize < 1 || td.ySize < 1) throw Error(path, "invalid tile size");
            m.tile = std::make_unique<Imf::DeepTiledInputPart>(*m.file, m.part);
        } else {
            m.scan = std::make_unique<Imf::DeepScanLineInputPart>(*m.file, m.part);
        }
    } catch (...) {
        rethrow_exr_error(path, "cannot read");
    }
}

DeepExrReader::~DeepExrReader() = default;

Bounds DeepExrReader::display_window() const { return impl_->display; }
Bounds DeepExrReader::data_window() const { return impl_->data; }
const std::vector<ChannelSpec>& DeepExrReader::channels() const { return impl_->specs; }
const Imf::Header& DeepExrReader::header() const { return *impl_->header; }
int DeepExrReader::part_index() const { return impl_->part; }
bool DeepExrReader::is_tiled() const { return impl_->tiled; }
bool DeepExrReader::declared_sorted() const { return impl_->declared_sorted; }
const std::vector<std::string>& DeepExrReader::warnings() const { return impl_->warnings; }

std::vector<std::string> DeepExrReader::views() const { return impl_->views; }
const std::string& DeepExrReader::view() const { return impl_->view; }

uint64_t DeepExrReader::sample_count(Bounds region) {
    Impl& m = *impl_;
    Bounds r = region.intersect(m.data);
    if (r.empty()) return 0;
    Impl::Box box = m.box_for(r);
    if (box.b.area() * sizeof(uint32_t) > m.options.max_memory)
        throw Error(path_, "the sample-count table of " + m.rows_text(box.b) + " needs " +
                               format_bytes(box.b.area() * sizeof(uint32_t)) +
                               ", more than the --max-memory cap of " +
                               format_bytes(m.options.max_memory));
    std::vector<uint32_t> counts;
    try {
        m.read_counts(box, counts);
    } catch (...) {
        rethrow_exr_error(path_, "cannot read sample counts of " + m.rows_text(box.b));
    }
    uint64_t total = 0;
    for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x)
            total += counts[size_t(y - box.b.y0) * size_t(box.b.width()) + size_t(x - box.b.x0)];
    return total;
}

DeepRows DeepExrReader::read(Bounds region, ReadReport* report) {
    Impl& m = *impl_;
    DeepRows out;
    out.region = region.empty() ? Bounds{region.x0, region.y0, region.x0, region.y0} : region;
    for (const auto& s : m.specs) out.channels.push_back(DeepChannel{s, {}, {}});
    out.sorted = m.z >= 0;
    const Bounds r = region.intersect(m.data);
    if (r.empty()) {
        out.offsets.assign(out.region.area() + 1, 0);
        return out;
    }
    const Impl::Box box = m.box_for(r);
    const Bounds& b = box.b;
    const size_t nchan = m.specs.size();
    const size_t area = b.area();

    // 1. The count table (plus one pointer per channel and pixel, and the prefix sums) must fit.
    const uint64_t table_bytes = uint64_t(area) * (sizeof(uint32_t) + sizeof(uint64_t) +
                                                   nchan * sizeof(char*));
    auto too_big = [&](uint64_t bytes) {
        return Error(path_, "needs " + format_bytes(bytes) + " for " + m.rows_text(b) +
                                ", more than the --max-memory cap of " +
                                format_bytes(m.options.max_memory));
    };
    if (table_bytes > m.options.max_memory) throw too_big(table_bytes);

    // One frame buffer for both passes: OpenEXR only reads samples after it has read the counts
    // through the same frame buffer. The pointer arrays are allocated now (their size is known) and
    // filled once the counts are in.
    std::vector<uint32_t> counts(area, 0);
    std::vector<uint64_t> first(area + 1, 0);
    std::vector<std::vector<float>> fvals(nchan);
    std::vector<std::vector<uint32_t>> uvals(nchan);
    std::vector<std::vector<char*>> ptrs(nchan);
    ReadReport rep;
    uint64_t total = 0;
    try {
        Imf::DeepFrameBuffer fb;
        const size_t cys = sizeof(uint32_t) * size_t(b.width());
        fb.insertSampleCountSlice(Imf::Slice(
            Imf::UINT, slice_base(counts.data(), b.x0, b.y0, sizeof(uint32_t), cys),
            sizeof(uint32_t), cys));
        const size_t pys = sizeof(char*) * size_t(b.width());
        for (size_t c = 0; c < nchan; ++c) {
            ptrs[c].assign(area, nullptr);
            fb.insert(m.file_names[c],
                      Imf::DeepSlice(m.specs[c].type == SampleType::Uint ? Imf::UINT : Imf::FLOAT,
                                     slice_base(ptrs[c].data(), b.x0, b.y0, sizeof(char*), pys),
                                     sizeof(char*), pys, 4));
        }
        if (m.tiled) {
            m.tile->setFrameBuffer(fb);
            m.tile->readPixelSampleCounts(box.tx0, box.tx1, box.ty0, box.ty1, 0, 0);
        } else {
            m.scan->setFrameBuffer(fb);
            m.scan->readPixelSampleCounts(b.y0, b.y1 - 1);
        }
        for (size_t p = 0; p < area; ++p) first[p + 1] = first[p] + counts[p];
        total = first[area];

        // 2. The samples must fit: check before allocating them.
        const uint64_t bytes = table_bytes + total * nchan * 4 * 2;  // decoded + the output copy
        if (total > (uint64_t(1) << 40) || bytes > m.options.max_memory) throw too_big(bytes);

        for (size_t c = 0; c < nchan; ++c) {
            char* base;
            if (m.specs[c].type == SampleType::Uint) {
                uvals[c].resize(total);
                base = reinterpret_cast<char*>(uvals[c].data());
            } else {
                fvals[c].resize(total);
                base = reinterpret_cast<char*>(fvals[c].data());
            }
            for (size_t p = 0; p < area; ++p) ptrs[c][p] = base + first[p] * 4;
        }
        if (m.tiled)
            m.tile->readTiles(box.tx0, box.tx1, box.ty0, box.ty1, 0, 0);
        else
            m.scan->readPixels(b.y0, b.y1 - 1);
    } catch (...) {
        rethrow_exr_error(path_, "cannot read " + m.rows_text(b));
    }
    // OpenEXR re-reads the counts with the samples; a file whose two tables disagree is damaged.
    for (size_t p = 0; p < area; ++p)
        if (first[p + 1] - first[p] != counts[p])
            throw Error(path_, "inconsistent sample counts in " + m.rows_text(b) + " (damaged file)");

    // 3. Copy the region out, sanitising and sorting each pixel.
    uint64_t region_samples = 0;
    for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x)
            region_samples += counts[size_t(y - b.y0) * size_t(b.width()) + size_t(x - b.x0)];
    rep.samples_read = region_samples;
    for (size_t c = 0; c < nchan; ++c) {
        if (m.specs[c].type == SampleType::Uint)
            out.channels[c].ids.reserve(region_samples);
        else
            out.channels[c].values.reserve(region_samples);
    }
    out.offsets.clear();
    out.offsets.reserve(out.region.area() + 1);
    out.offsets.push_back(0);
    std::vector<int> colour;
    for (size_t c = 0; c < nchan; ++c)
        if (int(c) != m.z && int(c) != m.zback && int(c) != m.alpha &&
            m.specs[c].type != SampleType::Uint)
            colour.push_back(int(c));
    const bool check_order = m.z >= 0 && !(m.options.trust_sorted_state && m.declared_sorted);
    std::vector<uint64_t> idx;
    uint64_t written = 0;
    for (int y = out.region.y0; y < out.region.y1; ++y) {
        for (int x = out.region.x0; x < out.region.x1; ++x) {
            if (!r.contains(x, y)) {
                out.offsets.push_back(written);
                continue;
            }
            const size_t p = size_t(y - b.y0) * size_t(b.width()) + size_t(x - b.x0);
            idx.clear();
            for (uint64_t s = first[p]; s < first[p + 1]; ++s) {
                if (m.z >= 0) {
                    float& z = fvals[size_t(m.z)][s];
                    if (!std::isfinite(z)) {
                        ++rep.nan_z_dropped;
                        continue;
                    }
                    if (m.zback >= 0) {
                        float& zb = fvals[size_t(m.zback)][s];
                        if (!std::isfinite(zb) || zb < z) {
                            zb = z;
                            ++rep.zback_fixed;
                        }
                    }
                }
                if (m.alpha >= 0) {
                    float& a = fvals[size_t(m.alpha)][s];
                    if (!(a >= 0.0f)) {  // negative or NaN
                        a = 0.0f;
                        ++rep.alpha_clamped;
                    } else if (a > 1.0f) {
                        for (int c : colour) fvals[size_t(c)][s] /= a;
                        a = 1.0f;
                        ++rep.alpha_clamped;
                    }
                }
                idx.push_back(s);
            }
            if (check_order && idx.size() > 1) {
                const float* z = fvals[size_t(m.z)].data();
                const float* zb = m.zback >= 0 ? fvals[size_t(m.zback)].data() : z;
                auto less = [&](uint64_t i, uint64_t j) {
                    return z[i] < z[j] || (z[i] == z[j] && zb[i] < zb[j]);
                };
                if (!std::is_sorted(idx.begin(), idx.end(), less)) {
                    std::stable_sort(idx.begin(), idx.end(), less);
                    ++rep.pixels_sorted;
                }
            }
            for (size_t c = 0; c < nchan; ++c) {
                if (m.specs[c].type == SampleType::Uint)
                    for (uint64_t s : idx) out.channels[c].ids.push_back(uvals[c][s]);
                else
                    for (uint64_t s : idx) out.channels[c].values.push_back(fvals[c][s]);
            }
            written += idx.size();
            out.offsets.push_back(written);
        }
    }
    if (report) report->add(rep);
    return out;
}

bool DeepExrReader::is_deep(const std::string& path) {
    try {
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) return false;
        check_exr_headers(path);
        Imf::MultiPartInputFile f(path.c_str(), Imf::globalThreadCount());
        for (int i = 0; i < f.parts(); ++i)
            if (is_deep_type(f.header(i))) return true;
    } catch (...) {
    }
    return false;
}

DeepRows read_deep_exr(const std::string& path, const ReadOptions& options, ReadReport* report) {
    DeepExrReader reader(path, options);
    return reader.read_all(report);
}

}  // namespace multirig
