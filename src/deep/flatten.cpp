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

void flatten_into(const DeepRows& rows, FlatImage& out, FlattenStats* stats, int threads) {
    require_z_and_a(rows);
    const SampleChannels roles(rows);
    const size_t nc = roles.colour.size();

    // Output channel of each deep colour channel (-1: not wanted), of A and of Z.
    std::vector<float*> colour_out(nc, nullptr);
    std::vector<const float*> colour_in(nc, nullptr);
    float* a_out = nullptr;
    float* z_out = nullptr;
    std::vector<std::pair<float*, float>> constant_out;  // channels the block lacks
    const Bounds todo = rows.region.intersect(out.data_window);
    for (auto& oc : out.channels) {
        const std::string& name = oc.spec.name;
        float* base = oc.values.data();
        if (name == "A") {
            a_out = base;
        } else if (name == "Z") {
            z_out = base;
        } else {
            bool found = false;
            for (size_t k = 0; k < nc; ++k)
                if (rows.channels[size_t(roles.colour[k])].spec.name == name) {
                    colour_out[k] = base;
                    found = true;
                }
            if (!found) constant_out.emplace_back(base, 0.0f);
        }
    }
    for (size_t k = 0; k < nc; ++k) colour_in[k] = rows.channels[size_t(roles.colour[k])].values.data();
    const float* z_in = rows.channels[size_t(roles.z)].values.data();
    const float* a_in = rows.channels[size_t(roles.alpha)].values.data();

    std::atomic<uint64_t> pixels{0}, early{0}, read{0};
    if (!todo.empty())
        parallel_rows(todo.y0, todo.y1, threads, [&](int y) {
            thread_local PixelScratch scratch;
            thread_local TidyPixel tidy;
            thread_local std::vector<float> acc;
            acc.assign(nc, 0.0f);
            uint64_t row_early = 0, row_read = 0;
            for (int x = todo.x0; x < todo.x1; ++x) {
                const size_t p = rows.pixel_index(x, y);
                const size_t o = out.index(x, y);
                float A = 0.0f, Z = kEmptyDepth;
                std::fill(acc.begin(), acc.end(), 0.0f);
                const uint64_t s0 = rows.offsets[p], s1 = rows.offsets[p + 1];
                if (pixel_is_tidy(rows, roles, p)) {
                    for (uint64_t s = s0; s < s1; ++s) {
                        const float a = a_in[s];
                        if (a != 0.0f && Z == kEmptyDepth) Z = z_in[s];
                        const float t = 1.0f - A;
                        for (size_t k = 0; k < nc; ++k) acc[k] += t * colour_in[k][s];
                        A += t * a;
                        ++row_read;
                        if (A >= kOpaqueAlpha) {
                            row_early += s + 1 < s1;
                            break;
                        }
                    }
                } else {
                    tidy_pixel(rows, roles, p, scratch, tidy);
                    const size_t n = tidy.size();
                    for (size_t i = 0; i < n; ++i) {
                        const float a = tidy.alpha[i];
                        if (a != 0.0f && Z == kEmptyDepth) Z = tidy.z[i];
                        ++row_read;
                        if (over_sample(A, acc.data(), nc, a, tidy.colour.data() + i * nc)) {
                            row_early += i + 1 < n;
                            break;
                        }
                    }
                }
                for (size_t k = 0; k < nc; ++k)
                    if (colour_out[k]) colour_out[k][o] = acc[k];
                if (a_out) a_out[o] = A;
                if (z_out) z_out[o] = Z;
                for (auto& [base, v] : constant_out) base[o] = v;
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
