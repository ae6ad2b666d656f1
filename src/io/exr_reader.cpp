#include "multirig/io/exr_reader.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiView.h>
#include <OpenEXR/ImfStandardAttributes.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <new>

#include "multirig/base/error.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/io/deep_part_decoder.h"
#include "multirig/io/exr_box.h"
#include "multirig/io/exr_core_file.h"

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
    s = printable(s);  // the library quotes names from the file: no control byte may pass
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

SampleType sample_type(Imf::PixelType t) {
    switch (t) {
        case Imf::UINT: return SampleType::Uint;
        case Imf::HALF: return SampleType::Half;
        default: return SampleType::Float;
    }
}

std::string view_of(const Imf::Header& h) { return h.hasView() ? h.view() : std::string(); }

bool declares_sorted(const Imf::Header& h) {
    return Imf::hasDeepImageState(h) &&
           (Imf::deepImageState(h) == Imf::DIS_SORTED || Imf::deepImageState(h) == Imf::DIS_TIDY);
}

std::string views_text(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s.append(s.empty() ? "" : ", ").append(x);
    return s.empty() ? std::string("the file has no views") : "views: " + printable(s);
}

}  // namespace

struct DeepExrReader::Impl {
    ReadOptions options;
    std::unique_ptr<ExrCoreFile> file;
    std::vector<int> parts;               // the parts read (passes), first = the chosen one
    std::vector<DeepPartDecoder> passes;  // one per part
    std::vector<ChannelSpec> specs;       // channels as read() returns them (the union)
    std::vector<std::string> warnings;
    std::vector<std::string> views;
    std::string view;
    bool declared_sorted = true;
    Bounds data;

    std::string part_label(int i) const {
        const Imf::Header& h = file->header(i);
        return h.hasName() ? "part '" + printable(h.name()) + "'" : "part " + std::to_string(i);
    }
    int choose_part(const std::string& path, const std::vector<int>& deep, bool part_views) const;
    void choose_view(const std::string& path, const Imf::Header& h, bool part_views);
    DeepDecodeSpec pass_spec(const std::string& path, int part) const;
};

int DeepExrReader::Impl::choose_part(const std::string& path, const std::vector<int>& deep,
                                     bool part_views) const {
    const int count = file->parts();
    if (options.part_index >= 0) {
        if (options.part_index >= count)
            throw Error(path, "no part " + std::to_string(options.part_index) + " (the file has " +
                                  std::to_string(count) + ")");
        return options.part_index;
    }
    if (!options.part.empty()) {
        for (int i = 0; i < count; ++i)
            if (file->header(i).hasName() && file->header(i).name() == options.part) return i;
        throw Error(path, "no part named '" + options.part + "'");
    }
    if (options.view.empty() || !part_views) return deep.front();
    for (int i : deep)
        if (view_of(file->header(i)) == options.view) return i;
    throw Error(path, "view '" + options.view + "' not present (" + views_text(views) + ")");
}

// The view being read: a part's `view` attribute, or one view of its `multiView` attribute.
void DeepExrReader::Impl::choose_view(const std::string& path, const Imf::Header& h, bool part_views) {
    const std::string& want = options.view;
    if (part_views) {
        view = view_of(h);
        if (!want.empty() && view != want)
            throw Error(path, part_label(parts.front()) + " is view '" + printable(view) + "', not '" + want + "'");
    } else if (Imf::hasMultiView(h) && !Imf::multiView(h).empty()) {
        views = Imf::multiView(h);
        view = want.empty() ? Imf::defaultViewName(views) : want;
        if (std::find(views.begin(), views.end(), view) == views.end())
            throw Error(path, "view '" + want + "' not present (" + views_text(views) + ")");
    } else if (!want.empty()) {
        throw Error(path, "view '" + want + "' not present (" + views_text({}) + ")");
    }
}

// Which channels of `part` come out, under which names, and the roles of Z, ZBack and A.
DeepDecodeSpec DeepExrReader::Impl::pass_spec(const std::string& path, int part) const {
    const Imf::Header& h = file->header(part);
    const bool multi = Imf::hasMultiView(h) && !Imf::multiView(h).empty();
    const Imf::ChannelList& all = h.channels();
    const Imf::ChannelList list = multi ? Imf::channelsInView(view, all, Imf::multiView(h)) : all;
    DeepDecodeSpec spec;
    std::map<std::string, std::string> named;  // name read -> the file's channel of that name
    int index = 0;
    for (auto it = all.begin(); it != all.end(); ++it, ++index) {
        if (!list.findChannel(it.name())) continue;
        const Imf::Channel& c = it.channel();
        if (c.xSampling != 1 || c.ySampling != 1)
            throw Error(path, "channel " + printable(it.name()) + " is subsampled (not allowed in deep images)");
        const std::string name = multi ? Imf::removeViewName(it.name(), view) : std::string(it.name());
        // The default view's channels are unprefixed, so "Z" and "left.Z" both read as its Z:
        // which one the file means cannot be told.
        if (const auto [at, added] = named.emplace(name, it.name()); !added)
            throw Error(path, "channels " + printable(at->second) + " and " + printable(it.name()) +
                                  " are both channel " + printable(name) + " of view '" +
                                  printable(view) + "'");
        int* role = name == "Z" ? &spec.z : name == "ZBack" ? &spec.zback : name == "A" ? &spec.alpha : nullptr;
        if (role) {
            if (c.type == Imf::UINT) throw Error(path, "channel " + name + " is unsigned int (must be half or float)");
            *role = int(spec.specs.size());
        }
        spec.file_channel.push_back(index);
        spec.specs.push_back({name, sample_type(c.type)});
    }
    const std::string in_view = view.empty() ? std::string() : " in view '" + printable(view) + "'";
    const std::string in_part = parts.size() > 1 ? " of " + part_label(part) : std::string();
    if (options.require_z_alpha) {
        if (spec.z < 0) throw Error(path, "no Z channel" + in_part + " (deep compositing needs depth)" + in_view);
        if (spec.alpha < 0) throw Error(path, "no A channel" + in_part + " (deep compositing needs alpha)" + in_view);
    }
    spec.check_order = spec.z >= 0 && !(options.trust_sorted_state && declares_sorted(h));
    spec.max_memory = options.max_memory;
    spec.threads = options.threads;
    return spec;
}

DeepExrReader::DeepExrReader(const std::string& path, ReadOptions options)
    : path_(path), impl_(std::make_unique<Impl>()) {
    Impl& m = *impl_;
    m.options = std::move(options);
    m.file = std::make_unique<ExrCoreFile>(path);
    std::vector<int> deep;
    for (int i = 0; i < m.file->parts(); ++i)
        if (is_deep_storage(m.file->storage(i))) deep.push_back(i);
    if (deep.empty()) throw Error(path, "not a deep image (flat OpenEXR file)");
    for (int i : deep) {  // views of the multi-part convention
        const std::string v = view_of(m.file->header(i));
        if (!v.empty() && std::find(m.views.begin(), m.views.end(), v) == m.views.end()) m.views.push_back(v);
    }
    const bool part_views = !m.views.empty();
    const int first = m.choose_part(path, deep, part_views);
    if (!is_deep_storage(m.file->storage(first))) throw Error(path, m.part_label(first) + " is not a deep image");
    m.parts = {first};
    if (m.options.part_index < 0 && m.options.part.empty()) {
        // Render passes stored as parts: every deep part of the same view is read and merged.
        const std::string v = view_of(m.file->header(first));
        for (int i = 0; i < m.file->parts(); ++i) {
            if (i == first || view_of(m.file->header(i)) != v) continue;
            if (is_deep_storage(m.file->storage(i)))
                m.parts.push_back(i);
            else
                m.warnings.push_back(path + ": " + m.part_label(i) + " is not deep; not read");
        }
    }
    m.choose_view(path, m.file->header(first), part_views);
    for (int p : m.parts) {
        m.passes.emplace_back(*m.file, p, m.pass_spec(path, p));
        m.data = m.data.unite(m.passes.back().data_window());
        m.declared_sorted = m.declared_sorted && declares_sorted(m.file->header(p));
    }
    if (m.passes.size() == 1) {
        m.specs = m.passes.front().spec().specs;
        return;
    }
    std::vector<DeepRows> shapes(m.passes.size());  // merge_passes' channel union, no pixels
    std::vector<const DeepRows*> ptrs;
    for (size_t k = 0; k < m.passes.size(); ++k) {
        for (const ChannelSpec& s : m.passes[k].spec().specs) shapes[k].channels.push_back({s, {}, {}});
        ptrs.push_back(&shapes[k]);
    }
    m.specs = concatenate_passes(ptrs, 1).specs();
}

DeepExrReader::~DeepExrReader() = default;

Bounds DeepExrReader::display_window() const { return to_bounds(header().displayWindow()); }
Bounds DeepExrReader::data_window() const { return impl_->data; }
const std::vector<ChannelSpec>& DeepExrReader::channels() const { return impl_->specs; }
const Imf::Header& DeepExrReader::header() const { return impl_->file->header(impl_->parts.front()); }
int DeepExrReader::part_index() const { return impl_->parts.front(); }
const std::vector<int>& DeepExrReader::part_indices() const { return impl_->parts; }
bool DeepExrReader::is_tiled() const { return impl_->passes.front().tiled(); }
bool DeepExrReader::declared_sorted() const { return impl_->declared_sorted; }
const std::vector<std::string>& DeepExrReader::warnings() const { return impl_->warnings; }
std::vector<std::string> DeepExrReader::views() const { return impl_->views; }
const std::string& DeepExrReader::view() const { return impl_->view; }

uint64_t DeepExrReader::sample_count(Bounds region) {
    uint64_t total = 0;
    for (const DeepPartDecoder& p : impl_->passes) total += p.sample_count(region);
    return total;
}

DeepRows DeepExrReader::read(Bounds region, ReadReport* report) {
    Impl& m = *impl_;
    if (m.passes.size() == 1) return m.passes.front().read(region, report);
    std::vector<DeepRows> rows;
    for (const DeepPartDecoder& p : m.passes) rows.push_back(p.read(region, report));
    std::vector<const DeepRows*> ptrs;
    for (const DeepRows& r : rows) ptrs.push_back(&r);
    try {
        return merge_passes(ptrs, m.options.threads);
    } catch (const Error& e) {
        // merge_passes names passes by index; the user knows them as parts.
        const std::string& w = e.where();
        if (w.rfind("pass ", 0) == 0) {
            const size_t k = std::stoul(w.substr(5));
            if (k < m.parts.size()) throw Error(path_, m.part_label(m.parts[k]) + ": " + e.problem());
        }
        throw;
    }
}

bool DeepExrReader::is_deep(const std::string& path) {
    try {
        ExrCoreFile f(path);
        for (int i = 0; i < f.parts(); ++i)
            if (is_deep_storage(f.storage(i))) return true;
    } catch (...) {
    }
    return false;
}

DeepRows read_deep_exr(const std::string& path, const ReadOptions& options, ReadReport* report) {
    DeepExrReader reader(path, options);
    return reader.read_all(report);
}

}  // namespace multirig
