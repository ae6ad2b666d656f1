#include "multirig/io/core_flat_writer.h"

#include <Imath/half.h>
#include <OpenEXR/ImfBoxAttribute.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFloatVectorAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfKeyCodeAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfRationalAttribute.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>
#include <OpenEXR/ImfTimeCodeAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <optional>

#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/io/exr_core_file.h"
#include "multirig/io/exr_zip.h"

// Chunks store the little-endian values as they are in memory.
static_assert(std::endian::native == std::endian::little,
              "the flat writer assumes a little-endian host");

namespace multirig {

namespace {

constexpr int kRowsPerChunk = 16;  // ZIP
constexpr int kZipLevel = 4;       // OpenEXR 3.1's default level

template <class A>
const A* as(const Imf::Attribute& a) {
    return dynamic_cast<const A*>(&a);
}

// One attribute of a C++ header onto the core part, by type; nullopt when the core API has no
// setter for it (the caller passes it on as the C++ library serialises it).
std::optional<exr_result_t> set_typed(exr_context_t c, int p, const char* n,
                                      const Imf::Attribute& a) {
    exr_result_t rv;
    if (auto* x = as<Imf::StringAttribute>(a))
        rv = exr_attr_set_string(c, p, n, x->value().c_str());
    else if (auto* x = as<Imf::IntAttribute>(a))
        rv = exr_attr_set_int(c, p, n, x->value());
    else if (auto* x = as<Imf::FloatAttribute>(a))
        rv = exr_attr_set_float(c, p, n, x->value());
    else if (auto* x = as<Imf::DoubleAttribute>(a))
        rv = exr_attr_set_double(c, p, n, x->value());
    else if (auto* x = as<Imf::V2iAttribute>(a)) {
        exr_attr_v2i_t v{{{x->value().x, x->value().y}}};
        rv = exr_attr_set_v2i(c, p, n, &v);
    } else if (auto* x = as<Imf::V2fAttribute>(a)) {
        exr_attr_v2f_t v{{{x->value().x, x->value().y}}};
        rv = exr_attr_set_v2f(c, p, n, &v);
    } else if (auto* x = as<Imf::V2dAttribute>(a)) {
        exr_attr_v2d_t v{{{x->value().x, x->value().y}}};
        rv = exr_attr_set_v2d(c, p, n, &v);
    } else if (auto* x = as<Imf::V3iAttribute>(a)) {
        exr_attr_v3i_t v{{{x->value().x, x->value().y, x->value().z}}};
        rv = exr_attr_set_v3i(c, p, n, &v);
    } else if (auto* x = as<Imf::V3fAttribute>(a)) {
        exr_attr_v3f_t v{{{x->value().x, x->value().y, x->value().z}}};
        rv = exr_attr_set_v3f(c, p, n, &v);
    } else if (auto* x = as<Imf::V3dAttribute>(a)) {
        exr_attr_v3d_t v{{{x->value().x, x->value().y, x->value().z}}};
        rv = exr_attr_set_v3d(c, p, n, &v);
    } else if (auto* x = as<Imf::Box2iAttribute>(a)) {
        const Imath::Box2i& b = x->value();
        exr_attr_box2i_t v{{{{b.min.x, b.min.y}}}, {{{b.max.x, b.max.y}}}};
        rv = exr_attr_set_box2i(c, p, n, &v);
    } else if (auto* x = as<Imf::Box2fAttribute>(a)) {
        const Imath::Box2f& b = x->value();
        exr_attr_box2f_t v{{{{b.min.x, b.min.y}}}, {{{b.max.x, b.max.y}}}};
        rv = exr_attr_set_box2f(c, p, n, &v);
    } else if (auto* x = as<Imf::M33fAttribute>(a)) {
        exr_attr_m33f_t v;
        std::memcpy(v.m, x->value().getValue(), sizeof v.m);
        rv = exr_attr_set_m33f(c, p, n, &v);
    } else if (auto* x = as<Imf::M33dAttribute>(a)) {
        exr_attr_m33d_t v;
        std::memcpy(v.m, x->value().getValue(), sizeof v.m);
        rv = exr_attr_set_m33d(c, p, n, &v);
    } else if (auto* x = as<Imf::M44fAttribute>(a)) {
        exr_attr_m44f_t v;
        std::memcpy(v.m, x->value().getValue(), sizeof v.m);
        rv = exr_attr_set_m44f(c, p, n, &v);
    } else if (auto* x = as<Imf::M44dAttribute>(a)) {
        exr_attr_m44d_t v;
        std::memcpy(v.m, x->value().getValue(), sizeof v.m);
        rv = exr_attr_set_m44d(c, p, n, &v);
    } else if (auto* x = as<Imf::ChromaticitiesAttribute>(a)) {
        const Imf::Chromaticities& k = x->value();
        exr_attr_chromaticities_t v{k.red.x,  k.red.y,  k.green.x, k.green.y,
                                    k.blue.x, k.blue.y, k.white.x, k.white.y};
        rv = exr_attr_set_chromaticities(c, p, n, &v);
    } else if (auto* x = as<Imf::RationalAttribute>(a)) {
        exr_attr_rational_t v{x->value().n, x->value().d};
        rv = exr_attr_set_rational(c, p, n, &v);
    } else if (auto* x = as<Imf::TimeCodeAttribute>(a)) {
        exr_attr_timecode_t v{x->value().timeAndFlags(), x->value().userData()};
        rv = exr_attr_set_timecode(c, p, n, &v);
    } else if (auto* x = as<Imf::KeyCodeAttribute>(a)) {
        const Imf::KeyCode& k = x->value();
        exr_attr_keycode_t v{k.filmMfcCode(), k.filmType(),      k.prefix(),       k.count(),
                             k.perfOffset(),  k.perfsPerFrame(), k.perfsPerCount()};
        rv = exr_attr_set_keycode(c, p, n, &v);
    } else if (auto* x = as<Imf::StringVectorAttribute>(a)) {
        std::vector<const char*> v;
        for (const auto& s : x->value()) v.push_back(s.c_str());
        rv = exr_attr_set_string_vector(c, p, n, int32_t(v.size()), v.data());
    } else if (auto* x = as<Imf::FloatVectorAttribute>(a)) {
        rv = exr_attr_set_float_vector(c, p, n, int32_t(x->value().size()), x->value().data());
    } else {
        return std::nullopt;
    }
    return rv;
}

void pass_on(exr_context_t c, int p, const std::string& path, const Imf::Header& h) {
    for (auto it = h.begin(); it != h.end(); ++it) {
        if (is_structural_attribute(it.name())) continue;
        if (const auto rv = set_typed(c, p, it.name(), it.attribute())) {
            core_check(*rv, path, std::string("cannot write attribute ") + it.name());
            continue;
        }
        Imf::StdOSStream bytes;
        it.attribute().writeValueTo(bytes, 2);
        const std::string raw = bytes.str();
        core_check(exr_attr_set_user(c, p, it.name(), it.attribute().typeName(),
                                     int32_t(raw.size()), raw.data()),
                   path, std::string("cannot write attribute ") + it.name());
    }
}

// The core API's write callback: `size` bytes at `offset` of the descriptor in `user_data`.
int64_t write_to_fd(exr_const_context_t ctxt, void* user_data, const void* buffer, uint64_t size,
                    uint64_t offset, exr_stream_error_func_ptr_t error_cb) {
    const int fd = *static_cast<const int*>(user_data);
    const char* p = static_cast<const char*>(buffer);
    uint64_t done = 0;
    while (done < size) {
        const ssize_t n = ::pwrite(fd, p + done, size_t(size - done), off_t(offset + done));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            error_cb(ctxt, EXR_ERR_WRITE_IO, "%s", std::strerror(n < 0 ? errno : ENOSPC));
            return -1;
        }
        done += uint64_t(n);
    }
    return int64_t(done);
}

}  // namespace

CoreFlatWriter::CoreFlatWriter(int fd, const std::string& path, Bounds display, Bounds data_window,
                               std::vector<ChannelSpec> channels, const ExrAttributes& attributes,
                               int threads)
    : path_(path),
      data_(data_window),
      channels_(std::move(channels)),
      threads_(threads),
      next_row_(data_window.y0) {
    std::sort(channels_.begin(), channels_.end(),
              [](const ChannelSpec& a, const ChannelSpec& b) { return a.name < b.name; });
    for (const ChannelSpec& c : channels_)
        row_bytes_ += size_t(data_.width()) * (c.type == SampleType::Half ? 2 : 4);
    exr_context_initializer_t init = core_context_initializer();
    // The library writes through our descriptor (write_fn): it never opens a file by name.
    fd_ = fd;
    init.user_data = &fd_;
    init.write_fn = &write_to_fd;
    core_check(exr_start_write(&ctx_, path_.c_str(), EXR_WRITE_FILE_DIRECTLY, &init), path_,
               "cannot write");
    try {
        define_part(display, attributes);
    } catch (...) {
        exr_finish(&ctx_);
        throw;
    }
}

CoreFlatWriter::~CoreFlatWriter() {
    if (ctx_) exr_finish(&ctx_);
}

void CoreFlatWriter::define_part(Bounds display, const ExrAttributes& attributes) {
    int p = 0;
    const std::string doing = "cannot write the header";
    core_check(exr_add_part(ctx_, nullptr, EXR_STORAGE_SCANLINE, &p), path_, doing);
    const exr_attr_box2i_t disp{{{{display.x0, display.y0}}}, {{{display.x1 - 1, display.y1 - 1}}}};
    const exr_attr_box2i_t data{{{{data_.x0, data_.y0}}}, {{{data_.x1 - 1, data_.y1 - 1}}}};
    const exr_attr_v2f_t centre{{{0.0f, 0.0f}}};
    core_check(exr_initialize_required_attr(ctx_, p, &disp, &data, 1.0f, &centre, 1.0f,
                                            EXR_LINEORDER_INCREASING_Y, EXR_COMPRESSION_ZIP),
               path_, doing);
    for (const ChannelSpec& c : channels_)
        core_check(exr_add_channel(ctx_, p, c.name.c_str(),
                                   c.type == SampleType::Half ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                                   EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1),
                   path_, doing);
    if (attributes.pass_on) pass_on(ctx_, p, path_, *attributes.pass_on);
    for (const auto& [k, s] : attributes.strings)
        core_check(exr_attr_set_string(ctx_, p, k.c_str(), s.c_str()), path_, doing);
    for (const auto& [k, x] : attributes.numbers)
        core_check(exr_attr_set_double(ctx_, p, k.c_str(), x), path_, doing);
    if (const ExrCamera* cam = attributes.camera_of("")) define_camera(p, *cam);
    core_check(exr_write_header(ctx_), path_, doing);
}

void CoreFlatWriter::define_camera(int p, const ExrCamera& cam) {
    const std::string doing = "cannot write the camera attributes";
    exr_attr_m44f_t m;
    for (const auto& [name, value] :
         {std::pair{"worldToCamera", &cam.world_to_camera}, {"worldToNDC", &cam.world_to_ndc}}) {
        for (int k = 0; k < 16; ++k) m.m[k] = (*value)[k / 4][k % 4];
        core_check(exr_attr_set_m44f(ctx_, p, name, &m), path_, doing);
    }
    core_check(exr_set_screen_window_width(ctx_, p, cam.screen_window_width), path_, doing);
    const exr_attr_v2f_t centre{{{cam.screen_window_center.x, cam.screen_window_center.y}}};
    core_check(exr_set_screen_window_center(ctx_, p, &centre), path_, doing);
}

void CoreFlatWriter::pack_row(const FlatImage& block, int y) {
    const int k = (y - data_.y0) / kRowsPerChunk;
    while (int(chunks_.size()) <= k - first_pending_) {
        const int c = first_pending_ + int(chunks_.size());
        const int rows = std::min(kRowsPerChunk, data_.y1 - data_.y0 - c * kRowsPerChunk);
        chunks_.emplace_back(size_t(rows) * row_bytes_);
    }
    uint8_t* out = chunks_[size_t(k - first_pending_)].data() +
                   size_t((y - data_.y0) % kRowsPerChunk) * row_bytes_;
    const size_t w = size_t(data_.width());
    for (const ChannelSpec& c : channels_) {
        const float* v = block.channels[size_t(block.find(c.name))].values.data() +
                         size_t(y - block.data_window.y0) * w;
        if (c.type == SampleType::Half) {
            for (size_t x = 0; x < w; ++x) {
                const uint16_t bits = Imath::half(v[x]).bits();
                std::memcpy(out + 2 * x, &bits, 2);
            }
            out += 2 * w;
        } else {
            std::memcpy(out, v, 4 * w);
            out += 4 * w;
        }
    }
}

void CoreFlatWriter::write_rows(const FlatImage& block) {
    const Bounds& b = block.data_window;
    if (b.x0 != data_.x0 || b.x1 != data_.x1 || b.y0 != next_row_ || b.y1 > data_.y1 || b.empty())
        throw Error(path_, "row block " + b.to_string() + " does not continue data window " +
                               data_.to_string() + " at row " + std::to_string(next_row_));
    for (const ChannelSpec& c : channels_) {
        const int i = block.find(c.name);
        if (i < 0) throw Error(path_, "row block has no channel " + c.name);
        if (block.channels[size_t(i)].values.size() != b.area())
            throw Error(path_, "channel " + c.name + " has the wrong size");
    }
    for (int y = b.y0; y < b.y1; ++y) pack_row(block, y);
    next_row_ = b.y1;
    // The chunks whose rows are all in: the block's whole chunks, and the last one at the end.
    const int complete = next_row_ == data_.y1
                             ? int((data_.height() + kRowsPerChunk - 1) / kRowsPerChunk)
                             : (next_row_ - data_.y0) / kRowsPerChunk;
    if (complete > first_pending_) write_chunks(first_pending_, complete);
}

void CoreFlatWriter::write_chunks(int first, int last) {
    const int n = last - first;
    std::vector<std::vector<uint8_t>> coded(static_cast<size_t>(n));
    parallel_rows(0, n, threads_, [&](int i) {
        const std::vector<uint8_t>& raw = chunks_[size_t(i)];
        exr_zip_compress(raw.data(), raw.size(), kZipLevel, coded[size_t(i)]);
    });
    for (int i = 0; i < n; ++i)
        core_check(exr_write_scanline_chunk(ctx_, 0, data_.y0 + (first + i) * kRowsPerChunk,
                                            coded[size_t(i)].data(), coded[size_t(i)].size()),
                   path_, "cannot write");
    chunks_.erase(chunks_.begin(), chunks_.begin() + n);
    first_pending_ = last;
}

void CoreFlatWriter::close() {
    if (!ctx_) return;
    if (next_row_ != data_.y1)
        throw Error(path_, "finished after row " + std::to_string(next_row_) + " of data window " +
                               data_.to_string());
    const exr_result_t rv = exr_finish(&ctx_);
    ctx_ = nullptr;
    core_check(rv, path_, "cannot write");
}

}  // namespace multirig
