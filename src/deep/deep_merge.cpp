#include "multirig/deep/deep_merge.h"

#include <algorithm>
#include <string>

#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/deep/channel_union.h"
#include "multirig/deep/deep_sample_rules.h"

namespace multirig {

namespace {

// The channel union (in order of first appearance) and the region union of the passes.
std::vector<ChannelSpec> channel_union(std::span<const DeepRows* const> passes, Bounds& region) {
    std::vector<ChannelSpec> specs;
    for (size_t k = 0; k < passes.size(); ++k) {
        const DeepRows& p = *passes[k];
        if (p.z_channel() < 0) throw Error("pass " + std::to_string(k), "has no Z channel");
        region = region.unite(p.region);
        for (const auto& c : p.channels)
            add_to_channel_union(specs, c.spec, "pass " + std::to_string(k), "an earlier pass");
    }
    return specs;
}

// out.offsets: per pixel counts (parallel), then their running sum.
void count_samples(std::span<const DeepRows* const> passes, DeepRows& out, int threads) {
    const Bounds region = out.region;
    const int w = region.width();
    out.offsets.assign(region.area() + 1, 0);
    parallel_rows(region.y0, region.y1, threads, [&](int y) {
        size_t p0 = size_t(y - region.y0) * size_t(w);
        for (const DeepRows* pass : passes) {
            if (y < pass->region.y0 || y >= pass->region.y1) continue;
            for (int x = pass->region.x0; x < pass->region.x1; ++x)
                out.offsets[p0 + size_t(x - region.x0) + 1] += pass->sample_count(x, y);
        }
    });
    for (size_t p = 0; p < region.area(); ++p) out.offsets[p + 1] += out.offsets[p];
}

// Where each output channel comes from: src[c][k] is pass k's channel for output channel c (-1:
// missing), zsrc[k] pass k's Z (a missing ZBack is Z: point samples).
struct ChannelSources {
    std::vector<std::vector<int>> src;
    std::vector<int> zsrc;
};

// Copies pixel (x, y) of every pass, one after the other, into `out` (allocated and offset) from
// its first sample `dst` on.
void concatenate_pixel(std::span<const DeepRows* const> passes, const ChannelSources& from, int x,
                       int y, uint64_t dst, DeepRows& out) {
    for (size_t k = 0; k < passes.size(); ++k) {
        const DeepRows& pass = *passes[k];
        if (!pass.region.contains(x, y)) continue;
        size_t pp = pass.pixel_index(x, y);
        uint64_t s0 = pass.offsets[pp], n = pass.offsets[pp + 1] - s0;
        if (n == 0) continue;
        for (size_t c = 0; c < out.channels.size(); ++c) {
            DeepChannel& oc = out.channels[c];
            int sc = from.src[c][k];
            if (sc < 0 && oc.spec.name == "ZBack") sc = from.zsrc[k];  // points
            if (sc < 0) continue;                                      // stays 0
            const DeepChannel& ic = pass.channels[size_t(sc)];
            if (oc.is_uint())
                std::copy_n(ic.ids.begin() + long(s0), n, oc.ids.begin() + long(dst));
            else
                std::copy_n(ic.values.begin() + long(s0), n, oc.values.begin() + long(dst));
        }
        dst += n;
    }
}

}  // namespace

DeepRows concatenate_passes(std::span<const DeepRows* const> passes, int threads) {
    DeepRows out;
    if (passes.empty()) return out;
    const std::vector<ChannelSpec> specs = channel_union(passes, out.region);
    const Bounds region = out.region;
    count_samples(passes, out, threads);
    const uint64_t total = out.offsets.back();

    ChannelSources from;
    from.src.assign(specs.size(), std::vector<int>(passes.size(), -1));
    for (size_t c = 0; c < specs.size(); ++c)
        for (size_t k = 0; k < passes.size(); ++k) from.src[c][k] = passes[k]->find(specs[c].name);
    for (const DeepRows* pass : passes) from.zsrc.push_back(pass->z_channel());
    for (const auto& s : specs) {
        DeepChannel dc{s, {}, {}};
        if (s.type == SampleType::Uint)
            dc.ids.assign(total, 0);
        else
            dc.values.assign(total, 0.0f);
        out.channels.push_back(std::move(dc));
    }
    parallel_rows(region.y0, region.y1, threads, [&](int y) {
        const size_t p0 = size_t(y - region.y0) * size_t(region.width());
        for (int x = region.x0; x < region.x1; ++x)
            concatenate_pixel(passes, from, x, y, out.offsets[p0 + size_t(x - region.x0)], out);
    });
    out.sorted = passes.size() == 1 && passes[0]->sorted;
    return out;
}

DeepRows merge_passes(std::span<const DeepRows* const> passes, int threads) {
    DeepRows cat = concatenate_passes(passes, threads);
    if (passes.empty()) return cat;
    if (cat.alpha_channel() < 0) throw Error("passes", "no pass has an A channel");
    return make_tidy(cat, threads);
}

}  // namespace multirig
