#include "multirig/io/png_writer.h"

#include <png.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "multirig/base/error.h"
#include "multirig/io/output_file.h"

namespace multirig {

float srgb_encode(float linear) {
    if (!(linear > 0.0f)) return 0.0f;  // also NaN
    if (linear >= 1.0f) return 1.0f;
    if (linear <= 0.0031308f) return 12.92f * linear;
    return 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

unsigned char srgb_encode_8bit(float linear) { return quantise_8bit(srgb_encode(linear)); }

unsigned char quantise_8bit(float display) {
    if (!(display > 0.0f)) return 0;  // also NaN
    return static_cast<unsigned char>(std::lround(std::min(display, 1.0f) * 255.0f));
}

namespace {
float float_of(uint32_t bits) {
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}
constexpr uint32_t kOneBits = 0x3F800000;  // 1.0f: from here on every code is 255
}  // namespace

Srgb8Table::Srgb8Table() {
    // first_[c]: bisection over the bits of the positive floats below 1 (the code only grows).
    first_[0] = 0;
    for (int c = 1; c <= 256; ++c) {
        uint32_t lo = 0, hi = kOneBits;  // code(lo) < c <= code(hi) (256: past every float)
        if (c == 256) {
            first_[c] = std::numeric_limits<float>::infinity();
            continue;
        }
        while (hi - lo > 1) {
            const uint32_t mid = lo + (hi - lo) / 2;
            (srgb_encode_8bit(float_of(mid)) >= c ? hi : lo) = mid;
        }
        first_[c] = float_of(hi);
    }
    bucket_.resize((kOneBits >> kShift) + 1);
    for (uint32_t i = 0; i < bucket_.size(); ++i)
        bucket_[i] = srgb_encode_8bit(float_of(i << kShift));
}

unsigned char Srgb8Table::operator()(float linear) const {
    if (!(linear > 0.0f)) return 0;  // also NaN
    if (linear >= 1.0f) return 255;
    uint32_t bits;
    std::memcpy(&bits, &linear, sizeof bits);
    unsigned c = bucket_[bits >> kShift];
    while (linear >= first_[c + 1]) ++c;  // a code or two further at most; first_[256] = inf
    return static_cast<unsigned char>(c);
}

const Srgb8Table& srgb_table() {
    static const Srgb8Table table;
    return table;
}

struct PngWriter::Impl {
    std::string path;
    OutputFile out;
    DisplayTransform display;
    std::vector<float> rgb;  // a row's colour, straight, then display-referred
    int width = 0, height = 0;
    bool alpha = false;
    FILE* fp = nullptr;
    png_structp png = nullptr;
    png_infop info = nullptr;
    int rows = 0;
    std::vector<png_byte> row;
    char message[256] = "";

    Impl(const std::string& p, const DisplayTransform& d) : path(p), out(p), display(d) {}
    ~Impl() {
        if (png) png_destroy_write_struct(&png, info ? &info : nullptr);
        if (fp) std::fclose(fp);
    }
    Error failure(const char* doing) const {
        return Error(path, std::string(doing) + (message[0] ? std::string(": ") + message : ""));
    }
};

namespace {
// libpng reports errors through longjmp; these wrappers keep the setjmp frames free of C++
// objects with destructors.
void on_error(png_structp png, png_const_charp msg) {
    auto* m = static_cast<char*>(png_get_error_ptr(png));
    std::snprintf(m, 256, "%s", msg);
    png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

// `text`: the display transform's description, the PNG's "multirig:display" text. The sRGB
// chunk says what a viewer should assume; with an OpenColorIO display it is the studio's
// display, which the text names.
bool png_begin(png_structp png, png_infop info, FILE* fp, int w, int h, bool alpha,
               png_text* text) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_init_io(png, fp);
    png_set_IHDR(png, info, png_uint_32(w), png_uint_32(h), 8,
                 alpha ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_set_text(png, info, text, 1);
    png_write_info(png, info);
    return true;
}
bool png_row(png_structp png, png_bytep row) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_write_row(png, row);
    return true;
}
void append_bytes(png_structp png, png_bytep data, png_size_t size) {
    static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<char*>(data), size);
}
void no_flush(png_structp) {}
bool png_memory(png_structp png, png_infop info, std::string* out, const unsigned char* pixels,
                int w, int h, int channels, int level) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_set_write_fn(png, out, append_bytes, no_flush);
    png_set_compression_level(png, level);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
    png_set_IHDR(png, info, png_uint_32(w), png_uint_32(h), 8,
                 channels == 4 ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < h; ++y)
        png_write_row(png,
                      const_cast<png_bytep>(pixels) + size_t(y) * size_t(w) * size_t(channels));
    png_write_end(png, info);
    return true;
}
bool png_end(png_structp png, png_infop info) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_write_end(png, info);
    return true;
}
}  // namespace

PngWriter::PngWriter(const std::string& path, int width, int height, bool keep_alpha,
                     const DisplayTransform& display)
    : impl_(std::make_unique<Impl>(path, display)) {
    Impl& m = *impl_;
    if (width <= 0 || height <= 0 || width > (1 << 24) || height > (1 << 24))
        throw Error(path, "cannot write a " + std::to_string(width) + "x" + std::to_string(height) + " PNG");
    m.width = width;
    m.height = height;
    m.alpha = keep_alpha;
    m.row.resize(size_t(width) * (keep_alpha ? 4 : 3));
    m.rgb.resize(size_t(width) * 3);
    // Through the temporary OutputFile created (a copy of its descriptor: fclose closes this one).
    const int fd = ::fcntl(m.out.fd(), F_DUPFD_CLOEXEC, 0);  // close-on-exec as the original
    m.fp = fd < 0 ? nullptr : ::fdopen(fd, "wb");
    if (!m.fp) {
        if (fd >= 0) ::close(fd);
        throw Error(path, "cannot create the file");
    }
    m.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, m.message, on_error, on_warning);
    if (!m.png) throw Error(path, "cannot start libpng");
    m.info = png_create_info_struct(m.png);
    if (!m.info) throw Error(path, "cannot start libpng");
    std::string key = "multirig:display", value = display.description();
    png_text text{};
    text.compression = PNG_TEXT_COMPRESSION_NONE;
    text.key = key.data();
    text.text = value.data();
    text.text_length = value.size();
    if (!png_begin(m.png, m.info, m.fp, width, height, keep_alpha, &text))
        throw m.failure("cannot write PNG");
}

PngWriter::~PngWriter() = default;

namespace {
float clamped_alpha(const float* a, int x) {
    const float al = a ? a[x] : 1.0f;
    return std::isnan(al) ? 0.0f : std::min(1.0f, std::max(0.0f, al));
}
}  // namespace

void PngWriter::write_row(const float* r, const float* g, const float* b, const float* a) {
    Impl& m = *impl_;
    float* o = m.rgb.data();
    for (int x = 0; x < m.width; ++x) {
        const float al = m.alpha ? clamped_alpha(a, x) : 1.0f;
        for (const float c : {r[x], g[x], b[x]}) *o++ = !m.alpha ? c : al > 0.0f ? c / al : 0.0f;
    }
    m.display.apply(m.rgb.data(), size_t(m.width));
    write_display_row(m.rgb.data(), a);
}

void PngWriter::write_display_row(const float* rgb, const float* a) {
    Impl& m = *impl_;
    if (m.rows >= m.height) throw Error(m.path, "more rows than the PNG's height");
    png_byte* o = m.row.data();
    for (int x = 0; x < m.width; ++x) {
        for (int c = 0; c < 3; ++c) *o++ = quantise_8bit(rgb[3 * x + c]);
        if (m.alpha) *o++ = static_cast<png_byte>(std::lround(clamped_alpha(a, x) * 255.0f));
    }
    if (!png_row(m.png, m.row.data())) throw m.failure("cannot write PNG");
    ++m.rows;
}

void PngWriter::write_8bit_row(const unsigned char* rgb) {
    Impl& m = *impl_;
    if (m.alpha) throw Error(m.path, "an 8-bit RGB row for an RGBA PNG");
    if (m.rows >= m.height) throw Error(m.path, "more rows than the PNG's height");
    std::copy_n(rgb, m.row.size(), m.row.data());
    if (!png_row(m.png, m.row.data())) throw m.failure("cannot write PNG");
    ++m.rows;
}

void PngWriter::close() {
    Impl& m = *impl_;
    if (!m.fp) return;
    if (m.rows != m.height)
        throw Error(m.path, "finished after " + std::to_string(m.rows) + " of " + std::to_string(m.height) + " rows");
    if (!png_end(m.png, m.info)) throw m.failure("cannot write PNG");
    png_destroy_write_struct(&m.png, &m.info);
    m.png = nullptr;
    m.info = nullptr;
    int rc = std::fclose(m.fp);
    m.fp = nullptr;
    if (rc != 0) throw Error(m.path, "cannot write PNG (disk full?)");
}

void PngWriter::finish() {
    close();
    impl_->out.commit();
}

std::string encode_png(const unsigned char* pixels, int width, int height, int channels,
                       int level) {
    if (width <= 0 || height <= 0 || width > (1 << 24) || height > (1 << 24) ||
        (channels != 3 && channels != 4) || level < 0 || level > 9)
        throw Error("PNG", "cannot encode a " + std::to_string(width) + "x" +
                               std::to_string(height) + "x" + std::to_string(channels) +
                               " PNG at level " + std::to_string(level));
    char message[256] = "";
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, message, on_error, on_warning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    std::string out;
    const bool ok = info && png_memory(png, info, &out, pixels, width, height, channels, level);
    png_destroy_write_struct(&png, info ? &info : nullptr);
    if (!ok) throw Error("PNG", std::string("cannot encode") + (message[0] ? ": " : "") + message);
    return out;
}

void write_png(const std::string& path, const FlatImage& image, bool keep_alpha,
               const DisplayTransform& display) {
    const Bounds& d = image.data_window;
    int r = image.find("R");
    if (r < 0) throw Error(path, "image has no R channel for the PNG");
    int g = image.find("G"), b = image.find("B"), a = image.find("A");
    if (g < 0) g = r;
    if (b < 0) b = r;
    PngWriter w(path, d.width(), d.height(), keep_alpha, display);
    const size_t wd = size_t(d.width());
    for (int y = 0; y < d.height(); ++y) {
        size_t o = size_t(y) * wd;
        w.write_row(image.channels[size_t(r)].values.data() + o,
                    image.channels[size_t(g)].values.data() + o,
                    image.channels[size_t(b)].values.data() + o,
                    a >= 0 ? image.channels[size_t(a)].values.data() + o : nullptr);
    }
    w.finish();
}

}  // namespace multirig
