#include "multirig/engines/engine_quadtree.h"

#include <chrono>
#include <cmath>

#include "multirig/base/error.h"
#include "multirig/engines/curvilinear_quadtree.h"
#include "multirig/engines/engine_march.h"
#include "multirig/engines/slice_path.h"

namespace multirig {

namespace {

// The tree's figures (EngineStats::quadtree).
void add_tree_stats(const CurvilinearQuadtree& tree, double build_seconds, QuadtreeStats& q) {
    ++q.trees;
    q.leaves += tree.leaves().size();
    if (q.depth_histogram.size() < size_t(tree.max_depth()) + 1)
        q.depth_histogram.resize(size_t(tree.max_depth()) + 1, 0);
    for (const QuadtreeLeaf& l : tree.leaves()) {
        q.empty_leaves += l.empty ? 1 : 0;
        ++q.depth_histogram[size_t(l.depth)];
    }
    q.build_seconds += build_seconds;
}

// The depth ranges of ray i's runs of non-empty leaves, ascending, each widened by `eps` (the
// tree's depth tolerance, curvilinear_quadtree.h).
void nonempty_runs(const CurvilinearQuadtree& tree, const BlendGeometry& g, int i, double eps,
                   DepthRuns& runs) {
    runs.clear();
    double run_t0 = -1, run_t1 = -1;
    auto close_run = [&] {
        if (run_t0 >= 0) runs.push_back({g.z_at(run_t0) - eps, g.z_at(run_t1) + eps});
    };
    for (uint32_t k = tree.seed(i); k != CurvilinearQuadtree::kNone; k = tree.next(k, i)) {
        const QuadtreeLeaf& l = tree.leaves()[k];
        if (l.empty) continue;
        if (run_t0 >= 0 && l.t0 == run_t1) {
            run_t1 = l.t1;
        } else {
            close_run();
            run_t0 = l.t0;
            run_t1 = l.t1;
        }
    }
    close_run();
}

}  // namespace

QuadtreeEngine::QuadtreeEngine(int max_depth) : max_depth_(max_depth) {
    if (max_depth < 1 || max_depth > kQuadtreeDepthMax)
        throw Error("quadtree_depth", "must be in [1, " + std::to_string(kQuadtreeDepthMax) +
                                          "], got " + std::to_string(max_depth));
}

void QuadtreeEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                                const std::vector<char>& active,
                                std::vector<std::vector<CastRayHit>>& hits,
                                EngineStats& stats) const {
    if (!begin_slice(g, active, hits)) return;
    const int W = g.camera().width;
    const auto tb = std::chrono::steady_clock::now();
    CurvilinearQuadtree tree;
    tree.build(g, in, max_depth_);
    add_tree_stats(tree,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - tb).count(),
                   stats.quadtree);

    const SlicePaths paths(g, in);
    const SideRow rows[2] = {side_row(in, 0, W), side_row(in, 1, W)};
    const double eps = 1e-6 * std::abs(g.zb());
    std::vector<uint64_t> volumes;
    DepthRuns runs;
    for (int i = 0; i < W; ++i) {
        if (!active[size_t(i)]) continue;
        auto& out = hits[size_t(i)];
        nonempty_runs(tree, g, i, eps, runs);
        uint64_t tests = 0, pixels = 0;
        for (int side = 0; side < 2; ++side) {
            pixels += paths[side].columns_in_frame(i);
            tests += march_ray(paths[side], rows[side], i, runs, volumes, out, stats);
        }
        finish_ray(out, tests, pixels, stats);
    }
}

}  // namespace multirig
