#include "multirig/engines/curvilinear_quadtree.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "multirig/blend/blend_geometry.h"

namespace multirig {

void CurvilinearQuadtree::build(const BlendGeometry& g, const SliceInputs& in, int max_depth) {
    assert(max_depth >= 1);
    g_ = &g;
    in_ = in;
    max_depth_ = std::max(1, max_depth);
    width_ = g.camera().width;
    leaves_.clear();
    links_.clear();
    first_row_.clear();
    build_stats_ = {};
    const int W = width_;
    for (int side = 0; side < 2; ++side) {
        SideData& d = side_[side];
        d.row = side_row(in, side, W);
        d.prefix_zback.clear();
        if (!d.row.depths.zback || W <= 0) continue;
        const uint64_t base = d.row.first(0);
        d.prefix_zback.resize(size_t(d.row.end(W - 1) - base));
        for (int c = 0; c < W; ++c) {
            float m = -INFINITY;
            for (uint64_t k = d.row.first(c); k < d.row.end(c); ++k) {
                m = std::max(m, std::max(d.row.depths.front(k), d.row.depths.back(k)));
                d.prefix_zback[size_t(k - base)] = m;
            }
        }
    }
    if (W <= 0) return;
    build_cell(0, W, 0.0, 1.0, 1);
    link();
}

bool CurvilinearQuadtree::side_empty(int side, int s0, int s1, double t0, double t1, double zlo,
                                     double zhi) {
    const BlendGeometry& g = *g_;
    const Camera& cam = g.camera();
    const Rig& rig = g.rig(side);
    const Eye e = in_.eye;
    double xmin = INFINITY, xmax = -INFINITY;
    for (double s : {double(s0), double(s1)}) {
        for (double x : g.sub_curve_x(e, s, t0, t1)) {
            xmin = std::min(xmin, x);
            xmax = std::max(xmax, x);
        }
    }
    // The projection is monotone in X for fixed z and in 1/z for fixed X: the extremes of the
    // box's image are at its corners.
    double umin = INFINITY, umax = -INFINITY;
    for (double x : {xmin, xmax})
        for (double z : {zlo, zhi}) {
            const double u = rig.project(cam, e, x, z);
            umin = std::min(umin, u);
            umax = std::max(umax, u);
        }
    if (!std::isfinite(umin) || !std::isfinite(umax)) return false;
    // The columns the box's rays may read: nearest taps floor(u) (+-1 for the root finder's
    // tolerance at a crossing), linear taps floor(u - 0.5) and floor(u - 0.5) + 1 (design.md 3.6),
    // all within [floor(u) - 1, floor(u) + 1].
    const double clo = std::floor(umin) - 1, chi = std::floor(umax) + 1;
    if (chi < 0 || clo > width_ - 1) return true;
    const int c0 = int(std::max(clo, 0.0)), c1 = int(std::min(chi, double(width_ - 1)));
    const SideData& d = side_[side];
    const float* Z = d.row.depths.z;
    for (int c = c0; c <= c1; ++c) {
        const float* first = Z + d.row.first(c);
        const float* last = Z + d.row.end(c);
        if (first == last) continue;
        ++build_stats_.pixels_searched;
        const float* k = std::lower_bound(first, last, zlo, [](float v, double x) { return v < x; });
        if (k != last && double(*k) <= zhi) return false;  // a sample starts inside
        // A sample in front of zlo that reaches it (volume), by the prefix maximum of ZBack.
        if (d.row.depths.zback && k != first &&
            double(d.prefix_zback[size_t(k - 1 - Z) - d.row.first(0)]) >= zlo)
            return false;
    }
    return true;
}

bool CurvilinearQuadtree::cell_empty(int s0, int s1, double t0, double t1) {
    ++build_stats_.cells_tested;
    const BlendGeometry& g = *g_;
    const double eps = 1e-6 * std::abs(g.zb());
    const double zlo = g.z_at(t0) - eps, zhi = g.z_at(t1) + eps;
    return side_empty(0, s0, s1, t0, t1, zlo, zhi) && side_empty(1, s0, s1, t0, t1, zlo, zhi);
}

void CurvilinearQuadtree::build_cell(int s0, int s1, double t0, double t1, int depth) {
    const bool empty = cell_empty(s0, s1, t0, t1);
    if (empty || depth >= max_depth_) {
        QuadtreeLeaf leaf;
        leaf.s0 = s0;
        leaf.s1 = s1;
        leaf.t0 = t0;
        leaf.t1 = t1;
        leaf.depth = depth;
        leaf.empty = empty;
        leaves_.push_back(leaf);
        return;
    }
    const double tm = 0.5 * (t0 + t1);
    if (s1 - s0 <= 1) {  // one column wide: split in t only
        build_cell(s0, s1, t0, tm, depth + 1);
        build_cell(s0, s1, tm, t1, depth + 1);
        return;
    }
    const int sm = s0 + (s1 - s0) / 2;
    build_cell(s0, sm, t0, tm, depth + 1);
    build_cell(s0, sm, tm, t1, depth + 1);
    build_cell(sm, s1, t0, tm, depth + 1);
    build_cell(sm, s1, tm, t1, depth + 1);
}

void CurvilinearQuadtree::link() {
    // Leaves by (t0, s0): leaves that share t0 are disjoint in s, so each group is sorted by s.
    std::vector<uint32_t> order(leaves_.size());
    for (uint32_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        const QuadtreeLeaf &la = leaves_[a], &lb = leaves_[b];
        return la.t0 != lb.t0 ? la.t0 < lb.t0 : la.s0 < lb.s0;
    });
    for (uint32_t k : order) {
        if (leaves_[k].t0 != 0.0) break;
        first_row_.push_back(k);
    }
    for (QuadtreeLeaf& leaf : leaves_) {
        leaf.link_begin = uint32_t(links_.size());
        if (leaf.t1 < 1.0) {
            // First leaf of the group t0 == leaf.t1 with s1 > leaf.s0.
            auto it = std::lower_bound(order.begin(), order.end(), leaf, [&](uint32_t a,
                                                                            const QuadtreeLeaf& l) {
                const QuadtreeLeaf& la = leaves_[a];
                return la.t0 != l.t1 ? la.t0 < l.t1 : la.s1 <= l.s0;
            });
            for (; it != order.end(); ++it) {
                const QuadtreeLeaf& n = leaves_[*it];
                if (n.t0 != leaf.t1 || n.s0 >= leaf.s1) break;
                links_.push_back(*it);
            }
            assert(links_.size() > leaf.link_begin);
        }
        leaf.link_end = uint32_t(links_.size());
    }
}

uint32_t CurvilinearQuadtree::seed(int ray) const {
    auto it = std::upper_bound(first_row_.begin(), first_row_.end(), ray,
                               [&](int r, uint32_t k) { return r < leaves_[k].s0; });
    if (it == first_row_.begin()) return kNone;
    const uint32_t k = *(it - 1);
    return ray < leaves_[k].s1 ? k : kNone;
}

uint32_t CurvilinearQuadtree::next(uint32_t leaf, int ray) const {
    const QuadtreeLeaf& l = leaves_[leaf];
    for (uint32_t q = l.link_begin; q < l.link_end; ++q) {
        const QuadtreeLeaf& n = leaves_[links_[q]];
        if (ray >= n.s0 && ray < n.s1) return links_[q];
    }
    return kNone;
}

uint32_t CurvilinearQuadtree::leaf_at(int ray, double t) const {
    uint32_t k = seed(ray);
    while (k != kNone && !(t < leaves_[k].t1)) {
        const uint32_t n = next(k, ray);
        if (n == kNone) break;
        k = n;
    }
    return k;
}

}  // namespace multirig
