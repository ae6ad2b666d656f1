#include "multirig/engines/engine_march.h"

#include <algorithm>
#include <cassert>

#include "multirig/blend/blend_geometry.h"

namespace multirig {

std::unique_ptr<Engine> make_march_engine() { return std::make_unique<MarchEngine>(); }

namespace {
struct ColumnRange {
    int column;
    double z0, z1;  // closed
    bool operator<(const ColumnRange& o) const {
        return column != o.column ? column < o.column : z0 < o.z0;
    }
};
}  // namespace

void MarchEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                             const std::vector<char>& active,
                             std::vector<std::vector<CastRayHit>>& hits,
                             EngineStats& stats) const {
    const int W = g.camera().width;
    assert(int(active.size()) == W);
    hits.resize(size_t(W));
    RayPath path;
    RayPath ray0[2];  // the path of ray 0 per side: every ray's is a shift of it
    for (int side = 0; side < 2; ++side) ray_path(g, side, in.eye, 0.5, ray0[side]);
    std::vector<ColumnRange> ranges;
    for (int i = 0; i < W; ++i) {
        auto& out = hits[size_t(i)];
        out.clear();
        if (!active[size_t(i)]) continue;
        const double s = i + 0.5;
        uint64_t tests = 0, pixels = 0;
        for (int side = 0; side < 2; ++side) {
            const DeepRows& rows = *in.side(side);
            assert(rows.sorted);
            const int zc = rows.z_channel(), zbc = rows.zback_channel();
            const float* Z = rows.channels[size_t(zc)].values.data();
            const float* ZB = zbc >= 0 ? rows.channels[size_t(zbc)].values.data() : nullptr;
            shifted_path(ray0[side], i, path);
            tests += path.crossings();
            ranges.clear();
            for (size_t j = 0; j < path.segments(); ++j) {
                const int c = path.columns[j];
                if (c >= 0 && c < W) {
                    ++pixels;
                    ranges.push_back({c, path.bounds[j], path.bounds[j + 1]});
                }
                // A boundary depth may belong to a neighbouring column (within the root tolerance).
                const int cb = g.column_of(side, in.eye, s, path.bounds[j]);
                if (cb != c && cb >= 0 && cb < W)
                    ranges.push_back({cb, path.bounds[j], path.bounds[j]});
            }
            std::sort(ranges.begin(), ranges.end());
            for (size_t r = 0; r < ranges.size();) {
                const int c = ranges[r].column;
                size_t r_end = r;
                double lo = ranges[r].z0, hi = ranges[r].z1;
                while (r_end < ranges.size() && ranges[r_end].column == c) {
                    lo = std::min(lo, ranges[r_end].z0);
                    hi = std::max(hi, ranges[r_end].z1);
                    ++r_end;
                }
                if (rows.region.contains(c, in.row)) {
                    const size_t p = rows.pixel_index(c, in.row);
                    const float* first = Z + rows.offsets[p];
                    const float* last = Z + rows.offsets[p + 1];
                    for (size_t q = r; q < r_end; ++q) {
                        const float* k = std::lower_bound(
                            first, last, ranges[q].z0, [](float v, double x) { return v < x; });
                        for (; k != last && double(*k) <= ranges[q].z1; ++k) {
                            const uint64_t sample = uint64_t(k - Z);
                            ++stats.samples_tested;
                            if (ZB && ZB[sample] > *k) continue;  // volume: below
                            if (takes_point(g, side, in.eye, s, path, c, *k))
                                out.push_back({int16_t(side), int32_t(c), sample, *k, *k});
                        }
                    }
                    if (ZB) {
                        const float* end = std::upper_bound(
                            first, last, hi, [](double x, float v) { return x < v; });
                        for (const float* k = first; k != end; ++k) {
                            const uint64_t sample = uint64_t(k - Z);
                            if (!(ZB[sample] > *k) || !(double(ZB[sample]) > lo)) continue;
                            ++stats.samples_tested;
                            take_volume(g, side, in.eye, s, path, c, sample, *k, ZB[sample], out);
                        }
                    }
                }
                r = r_end;
            }
        }
        finish_hits(out);
        stats.hits += out.size();
        stats.add_ray(tests, pixels);
    }
}

}  // namespace multirig
