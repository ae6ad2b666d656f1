#include "multirig/engines/engine_quadtree.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>

#include "multirig/blend/blend_geometry.h"
#include "multirig/engines/curvilinear_quadtree.h"
#include "multirig/engines/engine_choice.h"
#include "multirig/base/error.h"

namespace multirig {

void QuadtreeTotals::add(const QuadtreeTotals& o) {
    trees += o.trees;
    leaves += o.leaves;
    empty_leaves += o.empty_leaves;
    cells_tested += o.cells_tested;
    if (depth_histogram.size() < o.depth_histogram.size())
        depth_histogram.resize(o.depth_histogram.size(), 0);
    for (size_t d = 0; d < o.depth_histogram.size(); ++d) depth_histogram[d] += o.depth_histogram[d];
    build_seconds += o.build_seconds;
}

QuadtreeEngine::QuadtreeEngine(int max_depth) : max_depth_(max_depth) {
    if (max_depth < 1 || max_depth > 30)
        throw Error("quadtree_depth", "must be in [1, 30], got " + std::to_string(max_depth));
}

std::unique_ptr<Engine> make_quadtree_engine(int max_depth) {
    return std::make_unique<QuadtreeEngine>(max_depth);
}

QuadtreeTotals QuadtreeEngine::totals() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return totals_;
}

void QuadtreeEngine::reset_totals() {
    std::lock_guard<std::mutex> lock(mutex_);
    totals_ = {};
}

void fill_quadtree_stats(const Engine& engine, CompositeStats& stats) {
    const QuadtreeEngine* q = dynamic_cast<const QuadtreeEngine*>(&engine);
    if (!q) {
        if (const AutoEngine* a = dynamic_cast<const AutoEngine*>(&engine))
            q = a->quadtree();
    }
    if (!q) return;
    const QuadtreeTotals t = q->totals();
    stats.quadtree_trees += t.trees;
    stats.quadtree_leaves += t.leaves;
    stats.quadtree_empty_leaves += t.empty_leaves;
    if (stats.quadtree_depth_histogram.size() < t.depth_histogram.size())
        stats.quadtree_depth_histogram.resize(t.depth_histogram.size(), 0);
    for (size_t d = 0; d < t.depth_histogram.size(); ++d)
        stats.quadtree_depth_histogram[d] += t.depth_histogram[d];
    stats.quadtree_build_seconds += t.build_seconds;
}

namespace {

// One side's path, shared by every ray of the slice (see engine_quadtree.h): bounds, the column
// of each segment and the column_of of each segment's start bound, for ray 0 (s = 0.5).
struct SharedPath {
    RayPath path;
    std::vector<int> boundary_columns;
};

struct SideView {
    const DeepRows* rows;
    const float* Z;
    const float* ZB;
};

// take_volume (engine.cpp) for ray i with the path shared by every ray: the same pieces and the
// same decisions, but a piece that is a whole segment [b_j, b_j+1) takes the segment's column
// i + columns[j] (column_of at the same midpoint, exactly: column_of(i + 0.5, z) = i +
// column_of(0.5, z)) instead of evaluating delta again; clipped end pieces call column_of.
void take_volume_shared(const BlendGeometry& g, int side, Eye e, int i, const RayPath& path,
                        int c, uint64_t sample, double z, double zback,
                        std::vector<CastRayHit>& out) {
    if (path.bounds.empty()) return;
    const double lo = std::max(z, path.bounds.front());
    const double hi = std::min(zback, path.bounds.back());
    if (!(lo < hi)) return;
    const double s = i + 0.5;
    auto it = std::upper_bound(path.bounds.begin(), path.bounds.end(), lo);
    double p0 = lo;
    while (true) {
        const double p1 = (it != path.bounds.end() && *it < hi) ? *it : hi;
        if (p1 > p0) {
            const float f0 = float(p0), f1 = float(p1);
            if (f0 < f1) {
                const size_t k = size_t(it - path.bounds.begin());
                const bool whole = k >= 1 && k < path.bounds.size() && p0 == path.bounds[k - 1] &&
                                   p1 == path.bounds[k];
                const int col = whole ? i + path.columns[k - 1]
                                      : g.column_of(side, e, s, 0.5 * (p0 + p1));
                if (col == c) out.push_back({int16_t(side), int32_t(c), sample, f0, f1});
            }
        }
        if (p1 >= hi) break;
        p0 = p1;
        ++it;
    }
}

// The march engine's per-pixel work for one depth range of one column (engine_march.cpp): the
// point samples with Z in the closed [z0, z1] confirmed by takes_point, and the volume samples of
// the pixel in front of z1 that reach beyond z0, cut by take_volume over the whole path.
void march_pixel(const BlendGeometry& g, const SliceInputs& in, int side, const SideView& v,
                 int i, const RayPath& path, int c, double z0, double z1,
                 std::vector<uint64_t>& volumes_done, std::vector<CastRayHit>& out,
                 EngineStats& stats) {
    const double s = i + 0.5;
    const DeepRows& rows = *v.rows;
    const size_t p = rows.pixel_index(c, in.row);
    const float* Z = v.Z;
    const float* first = Z + rows.offsets[p];
    const float* last = Z + rows.offsets[p + 1];
    if (first == last) return;
    const float* k = std::lower_bound(first, last, z0, [](float x, double y) { return x < y; });
    for (; k != last && double(*k) <= z1; ++k) {
        const uint64_t sample = uint64_t(k - Z);
        ++stats.samples_tested;
        if (v.ZB && v.ZB[sample] > *k) continue;  // volume: below
        if (takes_point(g, side, in.eye, s, path, c, *k))
            out.push_back({int16_t(side), int32_t(c), sample, *k, *k});
    }
    if (!v.ZB) return;
    const float* end = k;  // first sample with Z > z1
    for (const float* q = first; q != end; ++q) {
        const uint64_t sample = uint64_t(q - Z);
        if (!(v.ZB[sample] > *q) || !(double(v.ZB[sample]) > z0)) continue;
        // take_volume cuts the sample along the whole path: once per ray and sample is enough.
        if (std::find(volumes_done.begin(), volumes_done.end(), sample) != volumes_done.end())
            continue;
        volumes_done.push_back(sample);
        ++stats.samples_tested;
        take_volume_shared(g, side, in.eye, i, path, c, sample, *q, v.ZB[sample], out);
    }
}

}  // namespace

void QuadtreeEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                                const std::vector<char>& active,
                                std::vector<std::vector<CastRayHit>>& hits,
                                EngineStats& stats) const {
    if (!begin_slice(g, active, hits)) return;
    const int W = g.camera().width;

    const auto tb = std::chrono::steady_clock::now();
    CurvilinearQuadtree tree;
    tree.build(g, in, max_depth_);
    const double build_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - tb).count();
    {
        QuadtreeTotals t;
        t.trees = 1;
        t.leaves = tree.leaves().size();
        t.cells_tested = tree.build_stats().cells_tested;
        t.depth_histogram.assign(size_t(max_depth_) + 1, 0);
        for (const QuadtreeLeaf& l : tree.leaves()) {
            t.empty_leaves += l.empty ? 1 : 0;
            ++t.depth_histogram[size_t(l.depth)];
        }
        t.build_seconds = build_s;
        std::lock_guard<std::mutex> lock(mutex_);
        totals_.add(t);
    }

    SharedPath shared[2];
    SideView views[2];
    for (int side = 0; side < 2; ++side) {
        ray_path(g, side, in.eye, 0.5, shared[side].path);
        const RayPath& P = shared[side].path;
        shared[side].boundary_columns.resize(P.segments());
        for (size_t j = 0; j < P.segments(); ++j)
            shared[side].boundary_columns[j] = g.column_of(side, in.eye, 0.5, P.bounds[j]);
        const DeepRows& rows = *in.side(side);
        const int zbc = rows.zback_channel();
        views[side] = {&rows, rows.channels[size_t(rows.z_channel())].values.data(),
                       zbc >= 0 ? rows.channels[size_t(zbc)].values.data() : nullptr};
    }

    const double eps = 1e-6 * std::abs(g.zb());
    std::vector<uint64_t> done;
    std::vector<std::array<double, 2>> runs;  // depth ranges of non-empty leaf runs, ascending
    for (int i = 0; i < W; ++i) {
        if (!active[size_t(i)]) continue;
        auto& out = hits[size_t(i)];
        // Traverse: collect runs of non-empty leaves along the ray.
        runs.clear();
        double run_t0 = -1, run_t1 = -1;
        for (uint32_t k = tree.seed(i); k != CurvilinearQuadtree::kNone; k = tree.next(k, i)) {
            const QuadtreeLeaf& l = tree.leaves()[k];
            if (l.empty) continue;
            if (run_t0 >= 0 && l.t0 == run_t1) {
                run_t1 = l.t1;
            } else {
                if (run_t0 >= 0) runs.push_back({g.z_at(run_t0) - eps, g.z_at(run_t1) + eps});
                run_t0 = l.t0;
                run_t1 = l.t1;
            }
        }
        if (run_t0 >= 0) runs.push_back({g.z_at(run_t0) - eps, g.z_at(run_t1) + eps});

        uint64_t tests = 0, pixels = 0;
        for (int side = 0; side < 2; ++side) {
            const RayPath& P = shared[side].path;
            const std::vector<int>& bcol = shared[side].boundary_columns;
            done.clear();  // volume samples are per side (absolute indices of that side's rows)
            for (size_t j = 0; j < P.segments(); ++j) {
                const int c = i + P.columns[j];
                pixels += (c >= 0 && c < W) ? 1 : 0;
            }
            size_t r = 0;
            for (size_t j = 0; j < P.segments() && r < runs.size(); ++j) {
                const double b0 = P.bounds[j], b1 = P.bounds[j + 1];
                while (r < runs.size() && runs[r][1] < b0) ++r;
                if (r == runs.size()) break;
                if (runs[r][0] > b1) continue;  // segment entirely in empty space
                // The crossing at the segment's start is an explicit test when it lies in a
                // non-empty run.
                if (j > 0 && b0 >= runs[r][0]) ++tests;
                const int c = i + P.columns[j];
                if (c >= 0 && c < W)
                    march_pixel(g, in, side, views[side], i, P, c, b0, b1, done, out, stats);
                const int cb = i + bcol[j];
                if (cb != c && cb >= 0 && cb < W)
                    march_pixel(g, in, side, views[side], i, P, cb, b0, b0, done, out, stats);
            }
        }
        finish_hits(out);
        stats.hits += out.size();
        stats.add_ray(tests, pixels);
    }
}

}  // namespace multirig
