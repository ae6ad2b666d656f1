// The curvilinear quadtree of one slice and eye of one blend interval (design.md 4.3; the paper,
// section 4, with its erratum).
//
// Space: curvilinear coordinates (s, t), s in [0, W) the ray's pixel coordinate (ray i is
// s = i + 0.5), t in [0, 1] the blend curve's parameter (depth z_at(t)). A cast ray is the
// vertical line s = i + 0.5 in this space.
//
// Build: the root cell [0, W) x [0, 1] has depth 1. A cell is a leaf when it is empty or its depth
// is max_depth; otherwise it splits into the quadrants [s0,sm]x[t0,tm], [s0,sm]x[tm,t1],
// [sm,s1]x[t0,tm], [sm,s1]x[tm,t1] with sm = floor((s0+s1)/2) (cell s bounds stay whole columns,
// so a ray never lies on a cell edge) and tm = (t0+t1)/2 (dyadic, exact); a cell one column wide
// splits in t only (two children). Branch nodes are never stored: recursion emits the leaves.
//
// Emptiness is CONSERVATIVE (a leaf marked empty holds no hit of any ray through it, for either
// side): for each side, X over the cell is bounded by the de Casteljau control values of the
// sub-curves t in [t0, t1] of the rays s0 and s1 (X is affine in s, so the s-extremes are at the
// ends), z by [z_at(t0), z_at(t1)] widened by 1e-6 zb (t_at/z_at round-trip error is <= 1e-9 zb);
// the four (X, z) extremes are projected into that rig's camera, giving a column range widened by
// one column each way and clipped to [0, W); each of those deep pixels is binary-searched for a
// point sample with Z in the depth range or a volume sample [Z, ZBack) meeting it (a per-slice
// prefix maximum of ZBack makes the volume check logarithmic too).
//
// Links: each leaf points to the leaves that touch its far edge t1 and share some s (its
// neighbours "in the viewing direction"); first_row() holds the leaves with t0 == 0, sorted by s.
// A ray finds its seed leaf by binary search in first_row() and follows next(leaf, ray) until
// kNone (t1 == 1 reached). Leaves tile [0, W) x [0, 1] without gaps or overlaps.
//
// Not thread-safe to build; const members may be called concurrently. One tree per slice: the
// engine builds it inside slice_hits, so slices are built and traversed in parallel by the
// compositor's row parallelism.
#pragma once

#include <cstdint>
#include <vector>

#include "multirig/engines/engine.h"
#include "multirig/engines/slice_path.h"

namespace multirig {

class BlendGeometry;

struct QuadtreeLeaf {
    int s0 = 0, s1 = 0;        ///< rays i with s0 <= i < s1 (pixel coordinates [s0, s1))
    double t0 = 0, t1 = 0;     ///< [t0, t1], dyadic
    int depth = 1;             ///< 1 = the root
    bool empty = true;         ///< conservative: true only when no sample can meet the cell
    uint32_t link_begin = 0;   ///< next neighbours: links()[link_begin, link_end)
    uint32_t link_end = 0;
};

struct QuadtreeBuildStats {
    uint64_t cells_tested = 0;   ///< emptiness tests (one per cell visited)
    uint64_t pixels_searched = 0;  ///< deep pixels binary-searched by those tests
};

class CurvilinearQuadtree {
public:
    static constexpr uint32_t kNone = UINT32_MAX;

    /// Builds the tree of `in` (row, eye, both sides) for blend geometry `g`. max_depth >= 1.
    /// Every pixel of [0, W) x {in.row} of both sides must exist and be sorted (SliceInputs).
    void build(const BlendGeometry& g, const SliceInputs& in, int max_depth);

    const std::vector<QuadtreeLeaf>& leaves() const { return leaves_; }
    const std::vector<uint32_t>& links() const { return links_; }
    /// Leaves with t0 == 0, ascending s0; they partition [0, W).
    const std::vector<uint32_t>& first_row() const { return first_row_; }
    int max_depth() const { return max_depth_; }
    const QuadtreeBuildStats& build_stats() const { return build_stats_; }

    /// The first-row leaf holding ray i (0 <= i < W): binary search.
    uint32_t seed(int ray) const;
    /// The neighbour of `leaf` at its far edge that holds ray i; kNone past t = 1.
    uint32_t next(uint32_t leaf, int ray) const;
    /// The leaf holding (ray i, t), t in [0, 1] (on an edge: the leaf whose t range starts there,
    /// or the last for t == 1). Walks from the seed.
    uint32_t leaf_at(int ray, double t) const;

    /// The conservative emptiness test of the cell [s0, s1) x [t0, t1] (exposed for tests).
    bool cell_empty(int s0, int s1, double t0, double t1);

private:
    void build_cell(int s0, int s1, double t0, double t1, int depth);
    bool side_empty(int side, int s0, int s1, double t0, double t1, double zlo, double zhi);
    void link();

    const BlendGeometry* g_ = nullptr;
    SliceInputs in_;
    int max_depth_ = 7;
    int width_ = 0;
    // Per side: the row's samples, and the prefix maximum of ZBack over each pixel's samples.
    struct SideData {
        SideRow row;
        std::vector<float> prefix_zback;  // indexed by sample - row.first(0)
    };
    SideData side_[2];
    std::vector<QuadtreeLeaf> leaves_;
    std::vector<uint32_t> links_;
    std::vector<uint32_t> first_row_;
    QuadtreeBuildStats build_stats_;
};

}  // namespace multirig
