// Oracle files for the io tests: deep OpenEXR images written and read with OpenEXR's own API
// directly (DeepScanLineOutputFile, DeepTiledOutputFile, MultiPartOutputFile, ...), so that the
// multirig reader is checked against files it did not write and its writers against a reader
// that is not its own.
#pragma once

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineInputPart.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfDeepScanLineOutputPart.h>
#include <OpenEXR/ImfDeepTiledInputPart.h>
#include <OpenEXR/ImfDeepTiledOutputFile.h>
#include <OpenEXR/ImfDeepTiledOutputPart.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfTileDescription.h>

#include "multirig/deep/deep_rows.h"
#include "multirig/io/exr_box.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace multirig::test {

/// A deep image as plain arrays over its data window (pixels row-major), values as float.
struct OracleImage {
    Imath::Box2i display, data;
    std::vector<std::pair<std::string, Imf::PixelType>> channels;
    std::vector<uint32_t> counts;             ///< per data-window pixel
    std::vector<std::vector<float>> values;   ///< per channel, samples in pixel order
    std::vector<uint64_t> first() const {
        std::vector<uint64_t> f(counts.size() + 1, 0);
        for (size_t p = 0; p < counts.size(); ++p) f[p + 1] = f[p] + counts[p];
        return f;
    }
    int width() const { return data.max.x - data.min.x + 1; }
    int height() const { return data.max.y - data.min.y + 1; }
    int channel(const std::string& name) const {
        for (size_t c = 0; c < channels.size(); ++c)
            if (channels[c].first == name) return int(c);
        return -1;
    }
};

/// A random image: 0..max_samples samples per pixel, Z increasing per pixel (sorted) unless
/// `shuffle`, ZBack >= Z, A in [0, 1], colour <= A, ids small integers. Values are chosen to be
/// exact in half where the channel is half.
inline OracleImage random_oracle(Imath::Box2i display, Imath::Box2i data,
                                 std::vector<std::pair<std::string, Imf::PixelType>> channels,
                                 int max_samples, unsigned seed) {
    OracleImage img{display, data, std::move(channels), {}, {}};
    std::mt19937 rng(seed);
    const size_t n = size_t(img.width()) * size_t(img.height());
    img.counts.resize(n);
    for (auto& c : img.counts) c = uint32_t(rng() % uint32_t(max_samples + 1));
    uint64_t total = 0;
    for (auto c : img.counts) total += c;
    img.values.assign(img.channels.size(), std::vector<float>(total));
    // Roles by the name after the last '.', so that "right.Z" is a depth too (multi-view).
    auto role = [&](size_t c) {
        const std::string& n = img.channels[c].first;
        auto dot = n.rfind('.');
        return dot == std::string::npos ? n : n.substr(dot + 1);
    };
    uint64_t s = 0;
    for (size_t p = 0; p < n; ++p) {
        float z = 1.0f + float(rng() % 64);
        for (uint32_t k = 0; k < img.counts[p]; ++k, ++s) {
            z += 0.5f + float(rng() % 8);  // strictly increasing: sorted
            float a = float(rng() % 257) / 256.0f;
            for (size_t c = 0; c < img.channels.size(); ++c) {
                float v;
                const std::string r = role(c);
                if (r == "Z") v = z;
                else if (r == "ZBack") v = z + float(rng() % 3) * 0.25f;  // some volume samples
                else if (r == "A") v = a;
                else if (img.channels[c].second == Imf::UINT) v = float(rng() % 1000);
                else v = a * float(rng() % 257) / 256.0f;
                if (img.channels[c].second == Imf::HALF) v = float(Imath::half(v));
                img.values[c][s] = v;
            }
        }
    }
    return img;
}

struct OraclePart {
    OracleImage image;
    std::string name, view;
    bool tiled = false;
    int tile_size = 16;
    std::vector<std::string> multi_view;  ///< written as the multiView attribute when non-empty
    Imf::Compression compression = Imf::ZIPS_COMPRESSION;
};

namespace detail {

struct OracleBuffers {
    std::vector<uint32_t> counts;
    std::vector<std::vector<Imath::half>> h;
    std::vector<std::vector<float>> f;
    std::vector<std::vector<uint32_t>> u;
    std::vector<std::vector<char*>> ptrs;
    Imf::DeepFrameBuffer fb;

    explicit OracleBuffers(const OracleImage& img) : counts(img.counts) {
        const int w = img.width();
        const auto first = img.first();
        const size_t n = counts.size();
        const size_t nc = img.channels.size();
        h.resize(nc);
        f.resize(nc);
        u.resize(nc);
        ptrs.resize(nc);
        auto base = [&](void* p, size_t xs) {
            return reinterpret_cast<char*>(reinterpret_cast<uintptr_t>(p) -
                                           (intptr_t(img.data.min.x) + intptr_t(img.data.min.y) * w) * intptr_t(xs));
        };
        fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, base(counts.data(), 4), 4, 4 * size_t(w)));
        for (size_t c = 0; c < nc; ++c) {
            const auto type = img.channels[c].second;
            char* data;
            size_t size;
            if (type == Imf::HALF) {
                h[c].assign(img.values[c].begin(), img.values[c].end());
                data = reinterpret_cast<char*>(h[c].data());
                size = 2;
            } else if (type == Imf::FLOAT) {
                f[c] = img.values[c];
                data = reinterpret_cast<char*>(f[c].data());
                size = 4;
            } else {
                for (float v : img.values[c]) u[c].push_back(uint32_t(v));
                data = reinterpret_cast<char*>(u[c].data());
                size = 4;
            }
            ptrs[c].resize(n);
            for (size_t p = 0; p < n; ++p) ptrs[c][p] = data + first[p] * size;
            fb.insert(img.channels[c].first,
                      Imf::DeepSlice(type, base(ptrs[c].data(), sizeof(char*)), sizeof(char*),
                                     sizeof(char*) * size_t(w), size));
        }
    }
};

inline Imf::Header oracle_header(const OraclePart& part, bool multi) {
    Imf::Header h(part.image.display, part.image.data);
    for (const auto& [name, type] : part.image.channels) h.channels().insert(name, Imf::Channel(type));
    h.compression() = part.compression;
    h.setType(part.tiled ? Imf::DEEPTILE : Imf::DEEPSCANLINE);
    if (part.tiled)
        h.setTileDescription(Imf::TileDescription(part.tile_size, part.tile_size, Imf::ONE_LEVEL));
    if (multi || !part.name.empty()) h.setName(part.name.empty() ? "part" : part.name);
    if (!part.view.empty()) h.setView(part.view);
    if (!part.multi_view.empty()) Imf::addMultiView(h, part.multi_view);
    return h;
}

template <class Out>
void write_part(Out& out, const OraclePart& part) {
    OracleBuffers buffers(part.image);
    out.setFrameBuffer(buffers.fb);
    if constexpr (requires { out.numXTiles(0); })
        out.writeTiles(0, out.numXTiles(0) - 1, 0, out.numYTiles(0) - 1, 0, 0);
    else
        out.writePixels(part.image.height());
}

}  // namespace detail

/// One part: Imf::DeepScanLineOutputFile or Imf::DeepTiledOutputFile.
inline void write_oracle(const std::string& path, const OraclePart& part) {
    Imf::Header h = detail::oracle_header(part, false);
    if (part.tiled) {
        Imf::DeepTiledOutputFile out(path.c_str(), h);
        detail::write_part(out, part);
    } else {
        Imf::DeepScanLineOutputFile out(path.c_str(), h);
        detail::write_part(out, part);
    }
}

/// Several parts: Imf::MultiPartOutputFile with deep scanline / deep tiled parts.
inline void write_oracle_parts(const std::string& path, const std::vector<OraclePart>& parts) {
    std::vector<Imf::Header> headers;
    for (const auto& p : parts) headers.push_back(detail::oracle_header(p, true));
    Imf::MultiPartOutputFile out(path.c_str(), headers.data(), int(headers.size()));
    for (size_t i = 0; i < parts.size(); ++i) {
        if (parts[i].tiled) {
            Imf::DeepTiledOutputPart p(out, int(i));
            detail::write_part(p, parts[i]);
        } else {
            Imf::DeepScanLineOutputPart p(out, int(i));
            detail::write_part(p, parts[i]);
        }
    }
}

/// Reads a deep part with OpenEXR's API (all non-uint channels as float).
inline OracleImage read_oracle(const std::string& path, int part = 0) {
    Imf::MultiPartInputFile file(path.c_str());
    const Imf::Header& h = file.header(part);
    OracleImage img;
    img.display = h.displayWindow();
    img.data = h.dataWindow();
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it)
        img.channels.push_back({it.name(), it.channel().type});
    const int w = img.width();
    const size_t n = size_t(w) * size_t(img.height());
    img.counts.assign(n, 0);
    auto base = [&](void* p, size_t xs) {
        return reinterpret_cast<char*>(reinterpret_cast<uintptr_t>(p) -
                                       (intptr_t(img.data.min.x) + intptr_t(img.data.min.y) * w) * intptr_t(xs));
    };
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, base(img.counts.data(), 4), 4, 4 * size_t(w)));
    std::vector<std::vector<char*>> ptrs(img.channels.size(), std::vector<char*>(n));
    std::vector<std::vector<uint32_t>> u(img.channels.size());
    for (size_t c = 0; c < img.channels.size(); ++c) {
        bool uint = img.channels[c].second == Imf::UINT;
        fb.insert(img.channels[c].first,
                  Imf::DeepSlice(uint ? Imf::UINT : Imf::FLOAT, base(ptrs[c].data(), sizeof(char*)),
                                 sizeof(char*), sizeof(char*) * size_t(w), 4));
    }
    auto fill = [&]() {
        auto first = img.first();
        img.values.assign(img.channels.size(), std::vector<float>(first[n]));
        for (size_t c = 0; c < img.channels.size(); ++c) {
            u[c].assign(first[n], 0);
            for (size_t p = 0; p < n; ++p)
                ptrs[c][p] = img.channels[c].second == Imf::UINT
                                 ? reinterpret_cast<char*>(u[c].data() + first[p])
                                 : reinterpret_cast<char*>(img.values[c].data() + first[p]);
        }
    };
    if (h.type() == Imf::DEEPTILE) {
        Imf::DeepTiledInputPart in(file, part);
        in.setFrameBuffer(fb);
        in.readPixelSampleCounts(0, in.numXTiles(0) - 1, 0, in.numYTiles(0) - 1, 0, 0);
        fill();
        in.readTiles(0, in.numXTiles(0) - 1, 0, in.numYTiles(0) - 1, 0, 0);
    } else {
        Imf::DeepScanLineInputPart in(file, part);
        in.setFrameBuffer(fb);
        in.readPixelSampleCounts(img.data.min.y, img.data.max.y);
        fill();
        in.readPixels(img.data.min.y, img.data.max.y);
    }
    for (size_t c = 0; c < img.channels.size(); ++c)
        if (img.channels[c].second == Imf::UINT)
            for (size_t s = 0; s < u[c].size(); ++s) img.values[c][s] = float(u[c][s]);
    return img;
}

/// Every pixel of `rows.region`: inside the oracle's data window, the same samples in the same
/// order with the same values (exact: both sides hold the file's values widened to float);
/// outside, no samples. `file_name` maps a DeepRows channel name to the oracle's (view prefixes).
inline void expect_rows_match_oracle(
    const DeepRows& rows, const OracleImage& img,
    const std::function<std::string(const std::string&)>& file_name = [](const std::string& s) { return s; }) {
    const Bounds dw = to_bounds(img.data);
    const auto first = img.first();
    ASSERT_EQ(rows.offsets.size(), rows.region.area() + 1);
    std::vector<int> map;
    for (const auto& ch : rows.channels) {
        int c = img.channel(file_name(ch.spec.name));
        ASSERT_GE(c, 0) << ch.spec.name;
        map.push_back(c);
    }
    int bad = 0;
    for (int y = rows.region.y0; y < rows.region.y1 && bad < 5; ++y)
        for (int x = rows.region.x0; x < rows.region.x1 && bad < 5; ++x) {
            uint32_t n = rows.sample_count(x, y);
            if (!dw.contains(x, y)) {
                if (n != 0) ++bad;
                EXPECT_EQ(n, 0u) << "outside the data window at " << x << "," << y;
                continue;
            }
            size_t p = size_t(y - dw.y0) * size_t(dw.width()) + size_t(x - dw.x0);
            if (n != img.counts[p]) ++bad;
            EXPECT_EQ(n, img.counts[p]) << "count at " << x << "," << y;
            if (n != img.counts[p]) continue;
            uint64_t s0 = rows.first_sample(x, y);
            for (size_t c = 0; c < rows.channels.size(); ++c)
                for (uint32_t k = 0; k < n; ++k) {
                    float got = rows.channels[c].as_float(s0 + k);
                    float want = img.values[size_t(map[c])][first[p] + k];
                    if (got != want) ++bad;
                    EXPECT_EQ(got, want) << rows.channels[c].spec.name << " at " << x << "," << y << " sample " << k;
                }
        }
}

/// Two DeepRows hold the same pixels: region, channels, offsets and every value bit for bit.
inline void expect_same_rows(const DeepRows& got, const DeepRows& want) {
    ASSERT_EQ(got.region, want.region);
    ASSERT_EQ(got.specs(), want.specs());
    ASSERT_EQ(got.offsets, want.offsets);
    for (size_t c = 0; c < want.channels.size(); ++c) {
        EXPECT_EQ(got.channels[c].values, want.channels[c].values) << want.channels[c].spec.name;
        EXPECT_EQ(got.channels[c].ids, want.channels[c].ids) << want.channels[c].spec.name;
    }
}

}  // namespace multirig::test
