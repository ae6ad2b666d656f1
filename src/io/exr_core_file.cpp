#include "multirig/io/exr_core_file.h"

#include <OpenEXR/ImfBoxAttribute.h>
#include <OpenEXR/ImfChannelListAttribute.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfCompressionAttribute.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFloatVectorAttribute.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfKeyCodeAttribute.h>
#include <OpenEXR/ImfLineOrderAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfOpaqueAttribute.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfPreviewImageAttribute.h>
#include <OpenEXR/ImfRationalAttribute.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>
#include <OpenEXR/ImfTimeCodeAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <new>

#include "multirig/base/error.h"
#include "multirig/base/regular_file.h"
#include "multirig/io/exr_reader.h"

namespace fs = std::filesystem;

namespace multirig {

namespace {

// The core library reports errors through a callback on the failing thread; the first message
// since the last check() is the most specific one (outer stages add "unable to ..." after it).
thread_local std::string t_core_message;

void keep_message(exr_const_context_t, exr_result_t, const char* msg) {
    if (t_core_message.empty() && msg) t_core_message = msg;
}

// The library's buffers are adopted by the deep decoder and freed with std::free: say so here.
void* core_alloc(size_t bytes) { return std::malloc(bytes); }
void core_free(void* p) { std::free(p); }

Imath::V2i v2(const exr_attr_v2i_t& v) { return {v.x, v.y}; }
Imath::V2f v2(const exr_attr_v2f_t& v) { return {v.x, v.y}; }
Imath::Box2i box(const exr_attr_box2i_t& b) { return {v2(b.min), v2(b.max)}; }

Imf::ChannelList channel_list(const exr_attr_chlist_t& cl) {
    Imf::ChannelList list;
    for (int i = 0; i < cl.num_channels; ++i) {
        const exr_attr_chlist_entry_t& e = cl.entries[i];
        list.insert(std::string(e.name.str, size_t(e.name.length)),
                    Imf::Channel(Imf::PixelType(e.pixel_type), e.x_sampling, e.y_sampling,
                                 e.p_linear != 0));
    }
    return list;
}

std::string text(const exr_attr_string_t& s) { return std::string(s.str, size_t(s.length)); }

// Attribute types the core API keeps as raw bytes (deepImageState, idmanifest, user types) are
// parsed by the C++ library's own reader for that type, or kept opaque when it has none.
void add_opaque(Imf::Header& h, const exr_attribute_t& a) {
    const exr_attr_opaquedata_t& o = *a.opaque;
    std::unique_ptr<Imf::Attribute> attr(Imf::Attribute::knownType(a.type_name)
                                             ? Imf::Attribute::newAttribute(a.type_name)
                                             : new Imf::OpaqueAttribute(a.type_name));
    Imf::StdISStream in;
    in.str(std::string(static_cast<const char*>(o.packed_data), size_t(o.size)));
    attr->readValueFrom(in, o.size, 2);
    h.insert(a.name, *attr);
}

template <class T, class V>
void put(Imf::Header& h, const char* name, const V& value) {
    h.insert(name, Imf::TypedAttribute<T>(T(value)));
}

// Numbers, vectors, matrices and boxes: false for any other type.
bool add_math_attribute(Imf::Header& h, const exr_attribute_t& a) {
    using namespace Imath;
    const char* n = a.name;
    switch (a.type) {
        case EXR_ATTR_BOX2I:
            put<Box2i>(h, n, box(*a.box2i));
            return true;
        case EXR_ATTR_BOX2F:
            put<Box2f>(h, n, Box2f(v2(a.box2f->min), v2(a.box2f->max)));
            return true;
        case EXR_ATTR_DOUBLE:
            put<double>(h, n, a.d);
            return true;
        case EXR_ATTR_FLOAT:
            put<float>(h, n, a.f);
            return true;
        case EXR_ATTR_FLOAT_VECTOR:
            put<std::vector<float>>(
                h, n,
                std::vector<float>(a.floatvector->arr, a.floatvector->arr + a.floatvector->length));
            return true;
        case EXR_ATTR_INT:
            put<int>(h, n, a.i);
            return true;
        case EXR_ATTR_M33F:
            put<M33f>(h, n, *reinterpret_cast<const float(*)[3][3]>(a.m33f->m));
            return true;
        case EXR_ATTR_M33D:
            put<M33d>(h, n, *reinterpret_cast<const double(*)[3][3]>(a.m33d->m));
            return true;
        case EXR_ATTR_M44F:
            put<M44f>(h, n, *reinterpret_cast<const float(*)[4][4]>(a.m44f->m));
            return true;
        case EXR_ATTR_M44D:
            put<M44d>(h, n, *reinterpret_cast<const double(*)[4][4]>(a.m44d->m));
            return true;
        case EXR_ATTR_V2I:
            put<V2i>(h, n, v2(*a.v2i));
            return true;
        case EXR_ATTR_V2F:
            put<V2f>(h, n, v2(*a.v2f));
            return true;
        case EXR_ATTR_V2D:
            put<V2d>(h, n, V2d(a.v2d->x, a.v2d->y));
            return true;
        case EXR_ATTR_V3I:
            put<V3i>(h, n, V3i(a.v3i->x, a.v3i->y, a.v3i->z));
            return true;
        case EXR_ATTR_V3F:
            put<V3f>(h, n, V3f(a.v3f->x, a.v3f->y, a.v3f->z));
            return true;
        case EXR_ATTR_V3D:
            put<V3d>(h, n, V3d(a.v3d->x, a.v3d->y, a.v3d->z));
            return true;
        default:
            return false;
    }
}

// The image-description types of OpenEXR (channels, compression, tiles, time codes, strings...):
// false for any other type.
bool add_imf_attribute(Imf::Header& h, const exr_attribute_t& a) {
    const char* n = a.name;
    switch (a.type) {
        case EXR_ATTR_CHLIST:
            put<Imf::ChannelList>(h, n, channel_list(*a.chlist));
            return true;
        case EXR_ATTR_CHROMATICITIES: {
            const auto& c = *a.chromaticities;
            put<Imf::Chromaticities>(
                h, n,
                Imf::Chromaticities({c.red_x, c.red_y}, {c.green_x, c.green_y},
                                    {c.blue_x, c.blue_y}, {c.white_x, c.white_y}));
            return true;
        }
        case EXR_ATTR_COMPRESSION:
            put<Imf::Compression>(h, n, Imf::Compression(a.uc));
            return true;
        case EXR_ATTR_ENVMAP:
            put<Imf::Envmap>(h, n, Imf::Envmap(a.uc));
            return true;
        case EXR_ATTR_KEYCODE: {
            const auto& k = *a.keycode;
            put<Imf::KeyCode>(h, n,
                              Imf::KeyCode(k.film_mfc_code, k.film_type, k.prefix, k.count,
                                           k.perf_offset, k.perfs_per_frame, k.perfs_per_count));
            return true;
        }
        case EXR_ATTR_LINEORDER:
            put<Imf::LineOrder>(h, n, Imf::LineOrder(a.uc));
            return true;
        case EXR_ATTR_PREVIEW:
            put<Imf::PreviewImage>(
                h, n,
                Imf::PreviewImage(a.preview->width, a.preview->height,
                                  reinterpret_cast<const Imf::PreviewRgba*>(a.preview->rgba)));
            return true;
        case EXR_ATTR_RATIONAL:
            put<Imf::Rational>(h, n, Imf::Rational(a.rational->num, a.rational->denom));
            return true;
        case EXR_ATTR_STRING:
            put<std::string>(h, n, text(*a.string));
            return true;
        case EXR_ATTR_STRING_VECTOR: {
            std::vector<std::string> v;
            for (int i = 0; i < a.stringvector->n_strings; ++i)
                v.push_back(text(a.stringvector->strings[i]));
            put<std::vector<std::string>>(h, n, v);
            return true;
        }
        case EXR_ATTR_TILEDESC: {
            const auto& t = *a.tiledesc;
            put<Imf::TileDescription>(
                h, n,
                Imf::TileDescription(t.x_size, t.y_size, Imf::LevelMode(EXR_GET_TILE_LEVEL_MODE(t)),
                                     Imf::LevelRoundingMode(EXR_GET_TILE_ROUND_MODE(t))));
            return true;
        }
        case EXR_ATTR_TIMECODE:
            put<Imf::TimeCode>(h, n,
                               Imf::TimeCode(a.timecode->time_and_flags, a.timecode->user_data));
            return true;
        default:
            return false;
    }
}

void add_attribute(Imf::Header& h, const exr_attribute_t& a) {
    if (!add_math_attribute(h, a) && !add_imf_attribute(h, a)) add_opaque(h, a);
}

const char* type_name(exr_storage_t s) {
    switch (s) {
        case EXR_STORAGE_TILED:
            return Imf::TILEDIMAGE.c_str();
        case EXR_STORAGE_DEEP_SCANLINE:
            return Imf::DEEPSCANLINE.c_str();
        case EXR_STORAGE_DEEP_TILED:
            return Imf::DEEPTILE.c_str();
        default:
            return Imf::SCANLINEIMAGE.c_str();
    }
}

// Opened as a regular file first (regular_file.h): a file that cannot be read says why
// (permission denied) instead of being taken for one that is not an OpenEXR file.
bool has_exr_magic(const std::string& path) {
    const int fd = open_regular_file(path);
    unsigned char m[4] = {0, 0, 0, 0};
    const bool read = ::pread(fd, m, 4, 0) == 4;
    ::close(fd);
    return read && m[0] == 0x76 && m[1] == 0x2f && m[2] == 0x31 && m[3] == 0x01;
}

}  // namespace

exr_context_initializer_t core_context_initializer() {
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = &keep_message;
    init.alloc_fn = &core_alloc;
    init.free_fn = &core_free;
    return init;
}

void core_check(exr_result_t rv, const std::string& path, const std::string& doing,
                const char* suffix) {
    std::string message;
    message.swap(t_core_message);
    if (rv == EXR_ERR_SUCCESS) return;
    // Not damage: the caller that knows how much it asked for says so (DeepPartDecoder::read).
    if (rv == EXR_ERR_OUT_OF_MEMORY) throw std::bad_alloc();
    if (message.empty()) message = exr_get_default_error_message(rv);
    message = printable(message);
    throw Error(path, doing + ": " + message + suffix);
}

void ExrCoreFile::check(exr_result_t rv, const std::string& doing) const {
    core_check(rv, path_, doing, " (damaged file?)");
}

ExrCoreFile::ExrCoreFile(const std::string& path) : path_(path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path, "no such file");
    if (!fs::is_regular_file(path, ec)) throw Error(path, "not a regular file");
    if (!has_exr_magic(path)) throw Error(path, "not an OpenEXR file");
    file_size_ = fs::file_size(path, ec);
    exr_context_initializer_t init = core_context_initializer();
    // Strict: every attribute's size is checked against its type and the file (exr_header_check.h
    // says why the lenient mode is not enough); files written by OpenEXR pass it.
    init.flags |= EXR_CONTEXT_FLAG_STRICT_HEADER;
    t_core_message.clear();
    exr_result_t rv = exr_start_read(&ctx_, path.c_str(), &init);
    if (rv != EXR_ERR_SUCCESS) {
        exr_finish(&ctx_);
        check(rv, "cannot read the header");
    }
    try {
        int parts = 0;
        check(exr_get_count(ctx_, &parts), "cannot read the header");
        for (int p = 0; p < parts; ++p) {
            // The offset table (8 bytes a chunk) is stored in the file and allocated whole by the
            // library on the first chunk request: a count that cannot be true stops here.
            int32_t chunks = 0;
            check(exr_get_chunk_count(ctx_, p, &chunks), "cannot read part " + std::to_string(p));
            const uint64_t table = uint64_t(std::max(chunks, 0)) * 8;
            if (table > file_size_)
                throw Error(path, "part " + std::to_string(p) + " claims " +
                                      std::to_string(chunks) + " chunks, more than a file of " +
                                      format_bytes(file_size_) + " can hold (damaged file)");
            exr_storage_t storage = EXR_STORAGE_SCANLINE;
            check(exr_get_storage(ctx_, p, &storage), "cannot read part " + std::to_string(p));
            storage_.push_back(storage);
            headers_.push_back(convert_header(p));
        }
    } catch (...) {
        exr_finish(&ctx_);
        t_core_message.clear();
        throw;
    }
}

ExrCoreFile::~ExrCoreFile() {
    if (ctx_) exr_finish(&ctx_);
}

Imf::Header ExrCoreFile::convert_header(int part) const {
    Imf::Header h;
    int32_t count = 0;
    check(exr_get_attribute_count(ctx_, part, &count), "cannot read the header");
    try {
        for (int32_t i = 0; i < count; ++i) {
            const exr_attribute_t* a = nullptr;
            check(exr_get_attribute_by_index(ctx_, part, EXR_ATTR_LIST_FILE_ORDER, i, &a),
                  "cannot read the header");
            add_attribute(h, *a);
        }
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(path_, std::string("cannot read the header: ") + e.what() + " (damaged file?)");
    }
    if (!h.hasType()) h.setType(type_name(storage_.at(size_t(part))));
    return h;
}

}  // namespace multirig
