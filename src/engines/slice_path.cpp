#include "multirig/engines/slice_path.h"

namespace multirig {

SideRow side_row(const SliceInputs& in, int side, int width) {
    const DeepRows& rows = *in.side(side);
    assert(rows.sorted);
    assert(width <= 0 ||
           (rows.region.contains(0, in.row) && rows.region.contains(width - 1, in.row)));
    return {rows.depths(), rows.offsets.data() + rows.pixel_index(0, in.row)};
}

SlicePaths::SlicePaths(const BlendGeometry& g, const SliceInputs& in) {
    for (int side = 0; side < 2; ++side)
        path_[side] = in.paths[side] ? in.paths[side] : &own_[side].emplace(g, side, in.eye);
}

SlicePath::SlicePath(const BlendGeometry& g, int side, Eye eye)
    : g_(&g), side_(side), eye_(eye), width_(g.camera().width), slots_(g.slots()) {
    const double za = g.za(), zb = g.zb();
    assert(za < zb);
    g.tap_crossings(side, eye, za, zb, bounds_);
    // Hard shape: the weights jump at switch_depth() (w_0 = 1 before it, 0 from it), so a volume
    // piece must end there even where the column does not jump (tap_crossings returns the switch
    // only where it does), or one piece would straddle both weights.
    if (g.spec().shape == RayShape::Hard) {
        const double zs = g.switch_depth();
        auto it = std::lower_bound(bounds_.begin(), bounds_.end(), zs);
        if (zs > za && zs < zb && (it == bounds_.end() || *it != zs)) bounds_.insert(it, zs);
    }
    bounds_.insert(bounds_.begin(), za);
    bounds_.push_back(zb);
    for (size_t j = 0; j + 1 < bounds_.size(); ++j) {
        shifts_.push_back(shift_at(0.5 * (bounds_[j] + bounds_[j + 1])));
        bound_shifts_.push_back(shift_at(bounds_[j]));
    }
    if (!shifts_.empty()) {
        min_shift_ = *std::min_element(shifts_.begin(), shifts_.end());
        max_shift_ = *std::max_element(shifts_.begin(), shifts_.end());
    }
}

size_t SlicePath::segment_of(double z) const {
    const auto it = std::upper_bound(bounds_.begin(), bounds_.end(), z);
    const size_t j = size_t(it - bounds_.begin());
    return std::clamp(j, size_t(1), segments()) - 1;
}

uint64_t SlicePath::columns_in_frame(int ray) const {
    // Most rays are inside the frame at every depth: no need to look at each segment.
    if (ray + min_shift_ >= 0 && ray + max_shift_ + slots_ - 1 < width_)
        return uint64_t(shifts_.size()) * uint64_t(slots_);
    uint64_t n = 0;
    for (int shift : shifts_)
        for (int slot = 0; slot < slots_; ++slot) {
            const int c = ray + shift + slot;
            n += (c >= 0 && c < width_) ? 1 : 0;
        }
    return n;
}

bool begin_slice(const BlendGeometry& g, const std::vector<char>& active,
                 std::vector<std::vector<CastRayHit>>& hits) {
    const int W = g.camera().width;
    assert(int(active.size()) == W);
    hits.resize(size_t(W));
    for (auto& h : hits) h.clear();
    return std::any_of(active.begin(), active.end(), [](char a) { return a != 0; });
}

void finish_ray(std::vector<CastRayHit>& hits, uint64_t tests, uint64_t pixels,
                EngineStats& stats) {
    sort_canonical(hits);
    hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
    stats.hits += hits.size();
    stats.volume_hits += uint64_t(
        std::count_if(hits.begin(), hits.end(), [](const CastRayHit& h) { return !h.is_point(); }));
    stats.add_ray(tests, pixels);
}

}  // namespace multirig
