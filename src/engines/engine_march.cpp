#include "multirig/engines/engine_march.h"

#include <algorithm>

#include "multirig/engines/slice_path.h"

namespace multirig {

namespace {

// One step of the march: ray i in deep pixel c (in [0, W)) over the closed depth range [z0, z1]:
// the point samples with Z in the range, then the volume samples in front of the range's end that
// reach beyond its start (each cut over the whole path by take_volume, so once per call of
// march_ray: `volumes` remembers them).
void march_pixel(const SlicePath& P, const SideRow& row, int i, int c, double z0, double z1,
                 std::vector<uint64_t>& volumes, std::vector<CastRayHit>& out,
                 EngineStats& stats) {
    const float* Z = row.depths.z;
    const float* first = Z + row.first(c);
    const float* last = Z + row.end(c);
    if (first == last) return;
    const KeepRay keep{i, &out};
    const float* k = std::lower_bound(first, last, z0, [](float x, double y) { return x < y; });
    for (; k != last && double(*k) <= z1; ++k) {
        const uint64_t sample = uint64_t(k - Z);
        ++stats.samples_tested;
        if (!row.depths.is_volume(sample)) take_point(P, c, sample, *k, keep);
    }
    if (!row.depths.zback) return;
    for (const float* q = first; q != k; ++q) {  // k: the first sample with Z > z1
        const uint64_t sample = uint64_t(q - Z);
        if (!row.depths.is_volume(sample) || !(double(row.depths.back(sample)) > z0)) continue;
        if (std::find(volumes.begin(), volumes.end(), sample) != volumes.end()) continue;
        volumes.push_back(sample);
        ++stats.samples_tested;
        take_volume(P, c, sample, *q, row.depths.back(sample), keep);
    }
}

}  // namespace

uint64_t march_ray(const SlicePath& P, const SideRow& row, int i, const DepthRuns& runs,
                   std::vector<uint64_t>& volumes, std::vector<CastRayHit>& out,
                   EngineStats& stats) {
    const int W = P.width();
    const std::vector<double>& b = P.bounds();
    volumes.clear();  // volume samples are per side (absolute indices of that side's rows)
    uint64_t tests = 0;
    size_t r = 0;
    for (size_t j = 0; j < P.segments() && r < runs.size(); ++j) {
        const double b0 = b[j], b1 = b[j + 1];
        while (r < runs.size() && runs[r][1] < b0) ++r;
        if (r == runs.size()) break;
        if (runs[r][0] > b1) continue;  // the segment lies in empty space
        // The crossing at the segment's start is an explicit test when it lies inside a run.
        if (j > 0 && b0 >= runs[r][0]) ++tests;
        // Each slot's column over the segment, and at its start bound the bound's columns that
        // the segment's do not cover (the slots read neighbouring columns: c, c + 1).
        const int c = i + P.segment_shift(j), cb = i + P.bound_shift(j);
        const int last = c + P.slots() - 1;
        for (int k = std::max(c, 0); k <= std::min(last, W - 1); ++k)
            march_pixel(P, row, i, k, b0, b1, volumes, out, stats);
        for (int k = std::max(cb, 0); k <= std::min(cb + P.slots() - 1, W - 1); ++k)
            if (k < c || k > last) march_pixel(P, row, i, k, b0, b0, volumes, out, stats);
    }
    return tests;
}

void MarchEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                             const std::vector<char>& active,
                             std::vector<std::vector<CastRayHit>>& hits,
                             EngineStats& stats) const {
    if (!begin_slice(g, active, hits)) return;
    const int W = g.camera().width;
    const SlicePaths paths(g, in);
    const SideRow rows[2] = {side_row(in, 0, W), side_row(in, 1, W)};
    const DepthRuns whole{{g.za(), g.zb()}};
    std::vector<uint64_t> volumes;
    for (int i = 0; i < W; ++i) {
        if (!active[size_t(i)]) continue;
        auto& out = hits[size_t(i)];
        uint64_t tests = 0, pixels = 0;
        for (int side = 0; side < 2; ++side) {
            tests += march_ray(paths[side], rows[side], i, whole, volumes, out, stats);
            pixels += paths[side].columns_in_frame(i);
        }
        finish_ray(out, tests, pixels, stats);
    }
}

}  // namespace multirig
