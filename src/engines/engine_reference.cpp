#include "multirig/engines/engine_reference.h"

#include <algorithm>
#include <cassert>

#include "multirig/blend/blend_geometry.h"

namespace multirig {

std::unique_ptr<Engine> make_reference_engine() { return std::make_unique<ReferenceEngine>(); }

void ReferenceEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                                 const std::vector<char>& active,
                                 std::vector<std::vector<CastRayHit>>& hits,
                                 EngineStats& stats) const {
    const int W = g.camera().width;
    assert(int(active.size()) == W);
    hits.resize(size_t(W));
    RayPath path;
    std::vector<int> candidates;
    for (int i = 0; i < W; ++i) {
        hits[size_t(i)].clear();
        if (!active[size_t(i)]) continue;
        const double s = i + 0.5;
        uint64_t tests = 0, pixels = 0;
        for (int side = 0; side < 2; ++side) {
            const DeepRows& rows = *in.side(side);
            ray_path(g, side, in.eye, s, path);
            tests += path.crossings();
            candidates = path.columns;
            // Boundary depths: column_of there may be a neighbour of both segments.
            for (size_t j = 0; j + 1 < path.bounds.size(); ++j)
                candidates.push_back(g.column_of(side, in.eye, s, path.bounds[j]));
            std::sort(candidates.begin(), candidates.end());
            candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
            for (int c : path.columns) pixels += (c >= 0 && c < W) ? 1 : 0;
            const int zc = rows.z_channel(), zbc = rows.zback_channel();
            for (int c : candidates) {
                if (c < 0 || c >= W || !rows.region.contains(c, in.row)) continue;
                const size_t p = rows.pixel_index(c, in.row);
                for (uint64_t k = rows.offsets[p]; k < rows.offsets[p + 1]; ++k) {
                    ++stats.samples_tested;
                    const double z = rows.channels[size_t(zc)].values[k];
                    const double zb = zbc >= 0 ? rows.channels[size_t(zbc)].values[k] : z;
                    if (zb > z)
                        take_volume(g, side, in.eye, s, path, c, k, z, zb, hits[size_t(i)]);
                    else if (takes_point(g, side, in.eye, s, path, c, z))
                        hits[size_t(i)].push_back({int16_t(side), int32_t(c), k, float(z),
                                                   float(z)});
                }
            }
        }
        finish_hits(hits[size_t(i)]);
        stats.hits += hits[size_t(i)].size();
        stats.add_ray(tests, pixels);
    }
}

}  // namespace multirig
