#include "multirig/deep/flatten.h"

#include <atomic>
#include <cassert>

#include "multirig/deep/deep_merge.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"

namespace multirig {
namespace {

void require_z_and_a(const DeepRows& rows) {
    if (rows.z_channel() < 0) throw Error("deep image", "flattening needs a Z channel");
    if (rows.alpha_channel() < 0) throw Error("deep image", "flattening needs an A channel");
    if (rows.channels[size_t(rows.alpha_channel())].is_uint() ||
        rows.channels[size_t(rows.z_channel())].is_uint())
        throw Error("deep image", "Z and A must be half or float channels");
}

}  // namespace

std::vector<ChannelSpec> flat_channel_specs(const DeepRows& rows) {
    require_z_and_a(rows);
    std::vector<ChannelSpec> out;
    for (int c : rows.colour_channels()) out.push_back(rows.channels[size_t(c)].spec);
    out.push_back(rows.channels[size_t(rows.alpha_channel())].spec);
    out.push_back({"Z", SampleType::Float});
    return out;
}

FlatImage flatten(const DeepRows& rows, Bounds display_window, FlattenStats* stats, int threads) {
    FlatImage out = make_flat_image(display_window, rows.region, flat_channel_specs(rows));
    flatten_into(rows, out, stats, threads);
    return out;
}

FlatImage flatten_passes(std::span<const DeepRows* const> passes, Bounds display_window,
                         FlattenStats* stats, int threads) {
    // OpenEXR's merge is the concatenation; flatten makes each pixel tidy as it goes.
    return flatten(concatenate_passes(passes, threads), display_window, stats, threads);
}

namespace {

// Where flatten_into reads a block's samples and writes its pixels.
struct FlattenChannels {
    size_t nc = 0;                        // colour channels of the block (SampleChannels::colour)
    std::vector<const float*> colour_in;  // [nc]
    const float* z_in = nullptr;
    const float* a_in = nullptr;
    std::vector<float*> colour_out;  // [nc]: the output channel of each colour (null: not wanted)
    float* a_out = nullptr;
    float* z_out = nullptr;
    std::vector<std::pair<float*, float>> constant_out;  // channels the block lacks
};

FlattenChannels bind_channels(const DeepRows& rows, const SampleChannels& roles, FlatImage& out) {
    FlattenChannels fc;
    fc.nc = roles.colour.size();
    fc.colour_out.assign(fc.nc, nullptr);
    for (auto& oc : out.channels) {
        const std::string& name = oc.spec.name;
        float* base = oc.values.data();
        if (name == "A") {
            fc.a_out = base;
        } else if (name == "Z") {
            fc.z_out = base;
        } else {
            bool found = false;
            for (size_t k = 0; k < fc.nc; ++k)
                if (rows.channels[size_t(roles.colour[k])].spec.name == name) {
                    fc.colour_out[k] = base;
                    found = true;
                }
            if (!found) fc.constant_out.emplace_back(base, 0.0f);
        }
    }
    for (size_t k = 0; k < fc.nc; ++k)
        fc.colour_in.push_back(rows.channels[size_t(roles.colour[k])].values.data());
    fc.z_in = rows.channels[size_t(roles.z)].values.data();
    fc.a_in = rows.channels[size_t(roles.alpha)].values.data();
    return fc;
}

// One flattened pixel: A, Z, and the counts of FlattenStats (colour in the caller's acc).
struct PixelOver {
    float A = 0.0f, Z = kEmptyDepth;
    uint64_t read = 0, early = 0;
};

// "over" of a tidy pixel's samples [s0, s1), read in place.
void over_tidy(const FlattenChannels& fc, uint64_t s0, uint64_t s1, float* acc, PixelOver& px) {
    for (uint64_t s = s0; s < s1; ++s) {
        const float a = fc.a_in[s];
        if (a != 0.0f && px.Z == kEmptyDepth) px.Z = fc.z_in[s];
        const float t = 1.0f - px.A;
        for (size_t k = 0; k < fc.nc; ++k) acc[k] += t * fc.colour_in[k][s];
        px.A += t * a;
        ++px.read;
        if (px.A >= kOpaqueAlpha) {
            px.early += s + 1 < s1;
            break;
        }
    }
}

// "over" of a pixel made tidy first (tidy_pixel).
void over_tidied(const TidyPixel& tidy, size_t nc, float* acc, PixelOver& px) {
    const size_t n = tidy.size();
    for (size_t i = 0; i < n; ++i) {
        const float a = tidy.alpha[i];
        if (a != 0.0f && px.Z == kEmptyDepth) px.Z = tidy.z[i];
        ++px.read;
        if (over_sample(px.A, acc, nc, a, tidy.colour.data() + i * nc)) {
            px.early += i + 1 < n;
            break;
        }
    }
}

void write_pixel(const FlattenChannels& fc, size_t o, const float* acc, const PixelOver& px) {
    for (size_t k = 0; k < fc.nc; ++k)
        if (fc.colour_out[k]) fc.colour_out[k][o] = acc[k];
    if (fc.a_out) fc.a_out[o] = px.A;
    if (fc.z_out) fc.z_out[o] = px.Z;
    for (auto& [base, v] : fc.constant_out) base[o] = v;
}

}  // namespace

void flatten_into(const DeepRows& rows, FlatImage& out, FlattenStats* stats, int threads) {
    require_z_and_a(rows);
    const SampleChannels roles(rows);
    const FlattenChannels fc = bind_channels(rows, roles, out);
    const Bounds todo = rows.region.intersect(out.data_window);
    std::atomic<uint64_t> pixels{0}, early{0}, read{0};
    if (!todo.empty())
        parallel_rows(todo.y0, todo.y1, threads, [&](int y) {
            thread_local PixelScratch scratch;
            thread_local TidyPixel tidy;
            thread_local std::vector<float> acc;
            acc.assign(fc.nc, 0.0f);
            uint64_t row_early = 0, row_read = 0;
            for (int x = todo.x0; x < todo.x1; ++x) {
                const size_t p = rows.pixel_index(x, y);
                PixelOver px;
                std::fill(acc.begin(), acc.end(), 0.0f);
                if (pixel_is_tidy(rows, roles, p)) {
                    over_tidy(fc, rows.offsets[p], rows.offsets[p + 1], acc.data(), px);
                } else {
                    tidy_pixel(rows, roles, p, scratch, tidy);
                    over_tidied(tidy, fc.nc, acc.data(), px);
                }
                write_pixel(fc, out.index(x, y), acc.data(), px);
                row_early += px.early;
                row_read += px.read;
            }
            pixels += uint64_t(todo.width());
            early += row_early;
            read += row_read;
        });
    if (stats) {
        FlattenStats s;
        s.pixels = pixels;
        s.early_exits = early;
        s.samples_read = read;
        s.dropped_uint = !roles.ids.empty();
        *stats += s;
    }
}

}  // namespace multirig
