#include "multirig/io/deep_part_decoder.h"

#include <Imath/half.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <numeric>

#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/exr_zip.h"

// The decoded chunk bytes are the file's little-endian values, used as they are.
static_assert(std::endian::native == std::endian::little,
              "the deep decoder assumes a little-endian host");

namespace multirig {

namespace {

struct FreeDeleter {
    void operator()(void* p) const { std::free(p); }
};

// Largest expansion of a stored block: none, RLE's 128 bytes from 2, or zlib's.
uint64_t max_expansion(exr_compression_t c) {
    return c == EXR_COMPRESSION_NONE ? 1 : c == EXR_COMPRESSION_RLE ? 64 : kMaxZipExpansion;
}

bool can_expand(exr_compression_t c, uint64_t stored, uint64_t claimed) {
    if (stored == claimed) return true;
    return stored < claimed && c != EXR_COMPRESSION_NONE &&
           claimed <= stored * max_expansion(c) + 64;
}

void widen_half(const uint8_t* src, float* dst, uint64_t n) {
    for (uint64_t i = 0; i < n; ++i) {
        uint16_t bits;
        std::memcpy(&bits, src + 2 * i, 2);
        dst[i] = imath_half_to_float(bits);
    }
}

}  // namespace

struct DeepPartDecoder::ExrChunk {
    Bounds box;                                      // the chunk's pixels
    std::unique_ptr<int32_t[], FreeDeleter> counts;  // per pixel, then the total
    std::unique_ptr<uint8_t[], FreeDeleter> raw;     // the samples in file layout
};

DeepPartDecoder::DeepPartDecoder(const ExrCoreFile& file, int part, DeepDecodeSpec spec)
    : file_(file), part_(part), spec_(std::move(spec)) {
    if (!is_deep_storage(file.storage(part)))
        throw Error(file.path(), "part " + std::to_string(part) + " is not deep");
    exr_const_context_t ctx = file.context();
    const std::string doing = "cannot read part " + std::to_string(part);
    exr_attr_box2i_t dw;
    file.check(exr_get_data_window(ctx, part, &dw), doing);
    // Half-open int bounds must not overflow: coordinates beyond 2^30 are refused.
    constexpr int kLimit = 1 << 30;
    if (std::min(dw.min.x, dw.min.y) < -kLimit || std::max(dw.max.x, dw.max.y) >= kLimit)
        throw Error(file.path(), "absurd data window (damaged file?)");
    data_ = Bounds{dw.min.x, dw.min.y, dw.max.x + 1, dw.max.y + 1};
    if (data_.empty()) data_ = Bounds{};
    file.check(exr_get_compression(ctx, part, &compression_), doing);
    tiled_ = file.storage(part) == EXR_STORAGE_DEEP_TILED;
    if (tiled_) {
        uint32_t tw = 0, th = 0;
        exr_tile_level_mode_t level;
        exr_tile_round_mode_t round;
        file.check(exr_get_tile_descriptor(ctx, part, &tw, &th, &level, &round), doing);
        if (tw < 1 || th < 1 || tw > (1u << 30) || th > (1u << 30))
            throw Error(file.path(), "invalid tile size (damaged file)");
        tile_w_ = int(tw), tile_h_ = int(th);
    } else {
        file.check(exr_get_scanlines_per_chunk(ctx, part, &lines_per_chunk_), doing);
        if (lines_per_chunk_ < 1)
            throw Error(file.path(), "invalid scan lines per chunk (damaged file)");
    }
    // Every pixel's count is stored (at most 1032:1 compressed): a data window far larger than
    // the file can describe is refused now, before any caller sizes buffers by it.
    const uint64_t least_stored = uint64_t(data_.area()) * 4 / max_expansion(compression_);
    if (least_stored > file.file_size())
        throw Error(file.path(), "a data window of " + std::to_string(data_.width()) + "x" +
                                     std::to_string(data_.height()) +
                                     " pixels cannot be stored in a file of " +
                                     format_bytes(file.file_size()) + " (damaged file)");
    const exr_attr_chlist_t* channels = nullptr;
    file.check(exr_get_channels(ctx, part, &channels), doing);
    for (int c = 0; c < channels->num_channels; ++c) {
        file_bytes_.push_back(channels->entries[c].pixel_type == EXR_PIXEL_HALF ? 2 : 4);
        file_sample_bytes_ += size_t(file_bytes_.back());
    }
    for (int c : spec_.file_channel)
        if (c < 0 || c >= int(file_bytes_.size()))
            throw Error(file.path(), "channel index out of range");
    for (size_t c = 0; c < spec_.specs.size(); ++c)
        if (int(c) != spec_.z && int(c) != spec_.zback && int(c) != spec_.alpha &&
            spec_.specs[c].type != SampleType::Uint)
            colour_.push_back(int(c));
}

std::string DeepPartDecoder::rows_text(const Bounds& b) const {
    return "rows " + std::to_string(b.y0) + "-" + std::to_string(b.y1 - 1);
}

Bounds DeepPartDecoder::chunk_box(const exr_chunk_info_t& ci) const {
    // Scanline chunks give their first pixel; tiles give their tile coordinates.
    const int x0 = tiled_ ? data_.x0 + ci.start_x * tile_w_ : ci.start_x;
    const int y0 = tiled_ ? data_.y0 + ci.start_y * tile_h_ : ci.start_y;
    return Bounds{x0, y0, x0 + ci.width, y0 + ci.height};
}

void DeepPartDecoder::check_sizes(const exr_chunk_info_t& ci) const {
    const Bounds box = chunk_box(ci);
    auto damaged = [&](const std::string& what) {
        return Error(file_.path(), rows_text(box) + ": " + what + " (damaged file)");
    };
    if (ci.width < 1 || ci.height < 1 || !data_.contains(box.x0, box.y0) ||
        !data_.contains(box.x1 - 1, box.y1 - 1))
        throw damaged("a chunk outside the data window");
    const uint64_t size = file_.file_size();
    if (ci.sample_count_data_offset > size ||
        ci.sample_count_table_size > size - ci.sample_count_data_offset || ci.data_offset > size ||
        ci.packed_size > size - ci.data_offset)
        throw damaged("a chunk extends past the end of the file");
    const uint64_t table = uint64_t(ci.width) * uint64_t(ci.height) * 4;
    const bool padded_table =
        compression_ == EXR_COMPRESSION_NONE && ci.sample_count_table_size > table;  // exr_zip.h
    if (!padded_table && !can_expand(compression_, ci.sample_count_table_size, table))
        throw damaged("a sample-count table of " + format_bytes(ci.sample_count_table_size) +
                      " cannot hold " + std::to_string(ci.width) + "x" + std::to_string(ci.height) +
                      " pixels");
    if (ci.unpacked_size % file_sample_bytes_)
        throw damaged(format_bytes(ci.unpacked_size) +
                      " of samples is not a whole number of samples");
    if (!can_expand(compression_, ci.packed_size, ci.unpacked_size))
        throw damaged("a chunk claims " + format_bytes(ci.unpacked_size) + " of samples from " +
                      format_bytes(ci.packed_size) + " stored");
}

std::vector<exr_chunk_info_t> DeepPartDecoder::chunk_infos(const Bounds& r) const {
    struct Coord {
        int x, y;
    };
    std::vector<Coord> coords;
    if (tiled_) {
        for (int ty = (r.y0 - data_.y0) / tile_h_; ty <= (r.y1 - 1 - data_.y0) / tile_h_; ++ty)
            for (int tx = (r.x0 - data_.x0) / tile_w_; tx <= (r.x1 - 1 - data_.x0) / tile_w_; ++tx)
                coords.push_back({tx, ty});
    } else {
        for (int y = data_.y0 + (r.y0 - data_.y0) / lines_per_chunk_ * lines_per_chunk_; y < r.y1;
             y += lines_per_chunk_)
            coords.push_back({0, y});
    }
    std::vector<exr_chunk_info_t> infos(coords.size());
    parallel_rows(0, int(coords.size()), spec_.threads, [&](int i) {
        const Coord c = coords[size_t(i)];
        exr_chunk_info_t& ci = infos[size_t(i)];
        const exr_result_t rv =
            tiled_ ? exr_read_tile_chunk_info(file_.context(), part_, c.x, c.y, 0, 0, &ci)
                   : exr_read_scanline_chunk_info(file_.context(), part_, c.y, &ci);
        const int y = tiled_ ? data_.y0 + c.y * tile_h_ : c.y;
        // A cut file keeps its offset table, whose last entries then point past its end: the
        // chunk's place is what fails, and its most common cause is a truncated copy.
        file_.check(rv, "cannot read " + rows_text({r.x0, y, r.x1, y + block_height()}) +
                            " (the file is truncated, or its chunk table damaged)");
        check_sizes(ci);
        // Each chunk must be the one asked for: a damaged leader that names other pixels would
        // make two chunks fill the same pixels' samples (and leave others to none).
        const int x = tiled_ ? data_.x0 + c.x * tile_w_ : data_.x0;
        const Bounds want{x, y, std::min(data_.x1, tiled_ ? x + tile_w_ : data_.x1),
                          std::min(data_.y1, y + block_height())};
        if (chunk_box(ci) != want)
            throw Error(file_.path(), rows_text(want) + ": the chunk stored there holds " +
                                          rows_text(chunk_box(ci)) + " (damaged file)");
    });
    return infos;
}

uint64_t DeepPartDecoder::check_memory(const std::vector<exr_chunk_info_t>& infos,
                                       const Bounds& region) const {
    // Everything a read allocates, from the chunk headers alone: the offsets, every chunk's
    // buffers (all are held until the offsets are known), and the output samples.
    uint64_t bytes = (uint64_t(region.area()) + 1) * sizeof(uint64_t), samples = 0;
    for (const exr_chunk_info_t& ci : infos) {
        bytes += (uint64_t(ci.width) * uint64_t(ci.height) + 1) * 4 + ci.sample_count_table_size +
                 ci.packed_size + ci.unpacked_size;
        samples += ci.unpacked_size / file_sample_bytes_;
    }
    bytes += samples * spec_.specs.size() * 4;
    if (bytes > spec_.max_memory)
        throw Error(file_.path(), "needs " + format_bytes(bytes) + " for " + rows_text(region) +
                                      ", more than the --max-memory cap of " +
                                      format_bytes(spec_.max_memory));
    return bytes;
}

DeepPartDecoder::ExrChunk DeepPartDecoder::decode(const exr_chunk_info_t& ci,
                                                  bool counts_only) const {
    ExrChunk c;
    c.box = chunk_box(ci);
    const std::string doing = "cannot read " + rows_text(c.box);
    exr_const_context_t ctx = file_.context();
    // Value-initialised, as EXR_DECODE_PIPELINE_INITIALIZER ({0}) does, without its missing-field
    // warning.
    exr_decode_pipeline_t d{};
    struct Destroy {
        exr_const_context_t ctx;
        exr_decode_pipeline_t* d;
        ~Destroy() { exr_decoding_destroy(ctx, d); }
    } destroy{ctx, &d};
    file_.check(exr_decoding_initialize(ctx, part_, &ci, &d), doing);
    d.decode_flags =
        EXR_DECODE_SAMPLE_COUNTS_AS_INDIVIDUAL | (counts_only ? EXR_DECODE_SAMPLE_DATA_ONLY : 0);
    file_.check(exr_decoding_choose_default_routines(ctx, part_, &d), doing);
    if (exr_zip_stage_handles(compression_)) d.decompress_fn = &exr_zip_decompress_stage;
    d.unpack_and_convert_fn = nullptr;  // unpack() writes the samples where they belong
    file_.check(exr_decoding_run(ctx, part_, &d), doing);
    // The counts are the file's: OpenEXR 3.1's core does not check that the stored cumulative
    // table never decreases, so an individual count may be negative. Each must be >= 0 and they
    // must add up to the chunk's total, else offsets built from them overrun the samples.
    const size_t pixels = size_t(ci.width) * size_t(ci.height);
    const int32_t total = d.sample_count_table[pixels];
    uint64_t sum = 0;
    bool negative = total < 0;
    for (size_t i = 0; i < pixels; ++i) {
        negative |= d.sample_count_table[i] < 0;
        sum += uint64_t(std::max(d.sample_count_table[i], 0));
    }
    if (negative || sum != uint64_t(total))
        throw Error(file_.path(), rows_text(c.box) +
                                      ": the sample-count table decreases "
                                      "(damaged file)");
    if (!counts_only && uint64_t(total) * file_sample_bytes_ != ci.unpacked_size)
        throw Error(file_.path(), rows_text(c.box) + ": the sample counts (" +
                                      std::to_string(total) +
                                      ") disagree with the chunk's size (damaged file)");
    // Adopt the count table and the decoded samples (the context allocates with std::malloc,
    // exr_core_file.cpp); where the library aliased a buffer, take it from both fields.
    if (static_cast<void*>(d.sample_count_table) == d.packed_sample_count_table) {
        d.packed_sample_count_table = nullptr;
        d.packed_sample_count_alloc_size = 0;
    }
    c.counts.reset(d.sample_count_table);
    d.sample_count_table = nullptr;
    d.sample_count_alloc_size = 0;
    if (!counts_only) {
        if (d.unpacked_buffer == d.packed_buffer) {
            d.packed_buffer = nullptr;
            d.packed_alloc_size = 0;
        }
        c.raw.reset(static_cast<uint8_t*>(d.unpacked_buffer));
        d.unpacked_buffer = nullptr;
        d.unpacked_alloc_size = 0;
    }
    return c;
}

namespace {

// Sorts samples [s0, s0 + n) of `out` by (Z, ZBack), stable; true when they were out of order.
bool sort_pixel(DeepRows& out, int z, int zback, uint64_t s0, uint32_t n) {
    const float* zv = out.channels[size_t(z)].values.data() + s0;
    const float* zb = zback >= 0 ? out.channels[size_t(zback)].values.data() + s0 : zv;
    auto less = [&](uint32_t i, uint32_t j) {
        return zv[i] < zv[j] || (zv[i] == zv[j] && zb[i] < zb[j]);
    };
    uint32_t k = 1;
    while (k < n && !less(k, k - 1)) ++k;
    if (k == n) return false;
    thread_local std::vector<uint32_t> order;
    thread_local std::vector<uint32_t> moved;
    order.resize(n);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), less);
    moved.resize(n);
    for (DeepChannel& ch : out.channels) {
        // Floats and ids move alike, as 32-bit words.
        uint32_t* v =
            ch.is_uint() ? ch.ids.data() + s0 : reinterpret_cast<uint32_t*>(ch.values.data() + s0);
        for (uint32_t i = 0; i < n; ++i) moved[i] = v[order[i]];
        std::copy(moved.begin(), moved.end(), v);
    }
    return true;
}

}  // namespace

void DeepPartDecoder::unpack(const ExrChunk& c, const Bounds& r, DeepRows& out, ReadReport& rep,
                             bool& drops) const {
    const Bounds in = c.box.intersect(r);
    if (in.empty()) return;
    const size_t w = size_t(c.box.width());
    const uint8_t* line = c.raw.get();
    std::vector<size_t> channel_start(file_bytes_.size() + 1, 0);  // bytes per line sample, prefix
    for (size_t k = 0; k < file_bytes_.size(); ++k)
        channel_start[k + 1] = channel_start[k] + size_t(file_bytes_[k]);
    float* z = spec_.z >= 0 ? out.channels[size_t(spec_.z)].values.data() : nullptr;
    float* zb = spec_.zback >= 0 ? out.channels[size_t(spec_.zback)].values.data() : nullptr;
    float* a = spec_.alpha >= 0 ? out.channels[size_t(spec_.alpha)].values.data() : nullptr;
    for (int y = c.box.y0; y < in.y1; ++y) {
        const int32_t* n = c.counts.get() + size_t(y - c.box.y0) * w;
        const auto sum = [&](int x0, int x1) {
            return std::accumulate(n + (x0 - c.box.x0), n + (x1 - c.box.x0), uint64_t(0));
        };
        const uint64_t line_samples = sum(c.box.x0, c.box.x1);
        if (y >= in.y0) {
            const uint64_t skip = sum(c.box.x0, in.x0), run = sum(in.x0, in.x1);
            const uint64_t dst = out.offsets[out.pixel_index(in.x0, y)];
            // (An empty run has no buffers to copy between: memcpy may not see their null.)
            for (size_t oc = 0; run > 0 && oc < spec_.file_channel.size(); ++oc) {
                const auto fc = size_t(spec_.file_channel[oc]);
                const uint8_t* src =
                    line + channel_start[fc] * line_samples + skip * size_t(file_bytes_[fc]);
                DeepChannel& ch = out.channels[oc];
                if (ch.is_uint())
                    std::memcpy(ch.ids.data() + dst, src, run * 4);
                else if (file_bytes_[fc] == 2)
                    widen_half(src, ch.values.data() + dst, run);
                else
                    std::memcpy(ch.values.data() + dst, src, run * 4);
            }
            // The sanitising rules of exr_reader.h, sample by sample where the samples landed.
            for (int x = in.x0; x < in.x1; ++x) {
                const size_t p = out.pixel_index(x, y);
                const uint64_t s0 = out.offsets[p], s1 = out.offsets[p + 1];
                bool nan = false;
                for (uint64_t s = s0; s < s1; ++s) {
                    if (z) {
                        if (!std::isfinite(z[s])) {
                            ++rep.nan_z_dropped;
                            nan = true;
                            continue;
                        }
                        if (zb && !(zb[s] >= z[s] && std::isfinite(zb[s]))) {
                            zb[s] = z[s];
                            ++rep.zback_fixed;
                        }
                    }
                    if (a) {
                        if (!(a[s] >= 0.0f)) {  // negative or NaN
                            a[s] = 0.0f;
                            ++rep.alpha_clamped;
                        } else if (a[s] > 1.0f) {
                            for (int cc : colour_) out.channels[size_t(cc)].values[s] /= a[s];
                            a[s] = 1.0f;
                            ++rep.alpha_clamped;
                        }
                    }
                }
                // Pixels that lose samples are sorted once compacted (drop_samples).
                if (nan)
                    drops = true;
                else if (spec_.check_order && z && s1 - s0 > 1 &&
                         sort_pixel(out, spec_.z, spec_.zback, s0, uint32_t(s1 - s0)))
                    ++rep.pixels_sorted;
            }
        }
        line += file_sample_bytes_ * line_samples;
    }
}

void DeepPartDecoder::drop_samples(DeepRows& out, ReadReport& rep) const {
    const float* z = out.channels[size_t(spec_.z)].values.data();
    uint64_t kept = 0, s1 = 0;
    for (size_t p = 0; p + 1 < out.offsets.size(); ++p) {
        const uint64_t s0 = s1;  // offsets[p] already holds the compacted start
        s1 = out.offsets[p + 1];
        const uint64_t first = kept;
        for (uint64_t s = s0; s < s1; ++s) {
            if (!std::isfinite(z[s])) continue;
            for (DeepChannel& ch : out.channels) {
                if (ch.is_uint())
                    ch.ids[kept] = ch.ids[s];
                else
                    ch.values[kept] = ch.values[s];
            }
            ++kept;
        }
        out.offsets[p + 1] = kept;
        if (spec_.check_order && kept - first < s1 - s0 && kept - first > 1 &&
            sort_pixel(out, spec_.z, spec_.zback, first, uint32_t(kept - first)))
            ++rep.pixels_sorted;
    }
    for (DeepChannel& ch : out.channels) {
        ch.ids.resize(ch.is_uint() ? kept : 0);
        ch.values.resize(ch.is_uint() ? 0 : kept);
    }
}

uint64_t DeepPartDecoder::sample_count(Bounds region) const {
    const Bounds r = region.intersect(data_);
    if (r.empty()) return 0;
    const std::vector<exr_chunk_info_t> infos = chunk_infos(r);
    std::vector<uint64_t> counted(infos.size(), 0);
    parallel_rows(0, int(infos.size()), spec_.threads, [&](int i) {
        const exr_chunk_info_t& ci = infos[size_t(i)];
        const Bounds box = chunk_box(ci);
        if (box.intersect(r) == box) {  // whole chunk: its size says how many samples it holds
            counted[size_t(i)] = ci.unpacked_size / file_sample_bytes_;
            return;
        }
        const uint64_t table = (uint64_t(box.area()) + 1) * 4 + ci.sample_count_table_size;
        if (table > spec_.max_memory)
            throw Error(file_.path(), "the sample-count table of " + rows_text(box) + " needs " +
                                          format_bytes(table) +
                                          ", more than the --max-memory cap of " +
                                          format_bytes(spec_.max_memory));
        const ExrChunk c = decode(ci, true);
        const Bounds in = box.intersect(r);
        for (int y = in.y0; y < in.y1; ++y)
            for (int x = in.x0; x < in.x1; ++x)
                counted[size_t(i)] += uint64_t(
                    c.counts[size_t(y - box.y0) * size_t(box.width()) + size_t(x - box.x0)]);
    });
    return std::accumulate(counted.begin(), counted.end(), uint64_t(0));
}

DeepRows DeepPartDecoder::read(Bounds region, ReadReport* report) const {
    DeepRows out;
    out.region = region.empty() ? Bounds{region.x0, region.y0, region.x0, region.y0} : region;
    for (const ChannelSpec& s : spec_.specs) out.channels.push_back(DeepChannel{s, {}, {}});
    out.sorted = spec_.z >= 0;
    const Bounds r = region.intersect(data_);
    if (r.empty()) {
        out.offsets.assign(out.region.area() + 1, 0);
        return out;
    }
    const std::vector<exr_chunk_info_t> infos = chunk_infos(r);
    const uint64_t bytes = check_memory(infos, out.region);
    try {
        read_chunks(infos, r, out, report);
    } catch (const std::bad_alloc&) {
        // Within --max-memory, yet the machine (ulimit, cgroup) has less: say how much, and the
        // two knobs that lower it (every thread decodes its own chunks at once).
        throw Error(file_.path(), "out of memory reading " + rows_text(r) + " (" +
                                      format_bytes(bytes) +
                                      " asked for); try fewer --threads or a lower --max-memory");
    }
    return out;
}

void DeepPartDecoder::read_chunks(const std::vector<exr_chunk_info_t>& infos, const Bounds& r,
                                  DeepRows& out, ReadReport* report) const {
    const int n = int(infos.size());
    std::vector<ExrChunk> chunks(infos.size());
    parallel_rows(0, n, spec_.threads,
                  [&](int i) { chunks[size_t(i)] = decode(infos[size_t(i)], false); });

    // Offsets: each pixel's count at p + 1, then one prefix sum.
    out.offsets.assign(out.region.area() + 1, 0);
    parallel_rows(0, n, spec_.threads, [&](int i) {
        const ExrChunk& c = chunks[size_t(i)];
        const Bounds in = c.box.intersect(r);
        for (int y = in.y0; y < in.y1; ++y)
            for (int x = in.x0; x < in.x1; ++x)
                out.offsets[out.pixel_index(x, y) + 1] = uint64_t(
                    c.counts[size_t(y - c.box.y0) * size_t(c.box.width()) + size_t(x - c.box.x0)]);
    });
    std::partial_sum(out.offsets.begin(), out.offsets.end(), out.offsets.begin());
    const uint64_t total = out.offsets.back();
    for (DeepChannel& ch : out.channels) {
        if (ch.is_uint())
            ch.ids.resize(total);
        else
            ch.values.resize(total);
    }

    std::vector<ReadReport> reports(chunks.size());
    std::vector<char> drops(chunks.size(), 0);
    parallel_rows(0, n, spec_.threads, [&](int i) {
        bool dropped = false;
        unpack(chunks[size_t(i)], r, out, reports[size_t(i)], dropped);
        drops[size_t(i)] = dropped;
        chunks[size_t(i)] = ExrChunk{};  // free the chunk as soon as its samples are out
    });
    ReadReport rep;
    for (const ReadReport& x : reports) rep.add(x);
    rep.samples_read = total;
    if (std::find(drops.begin(), drops.end(), 1) != drops.end()) drop_samples(out, rep);
    if (report) report->add(rep);
}

}  // namespace multirig
