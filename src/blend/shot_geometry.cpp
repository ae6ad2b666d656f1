#include "multirig/blend/shot_geometry.h"

#include <algorithm>
#include <cassert>

namespace multirig {

ShotGeometry::ShotGeometry(const Camera& camera, std::vector<Rig> rigs,
                           std::vector<BlendSettings> blends)
    : camera_(camera), rigs_(std::move(rigs)), blends_(std::move(blends)) {
    assert(blends_.empty() || blends_.size() + 1 == rigs_.size());
    geometries_.reserve(blends_.size());
    for (size_t m = 0; m < blends_.size(); ++m)
        geometries_.emplace_back(camera_, rigs_[m], rigs_[m + 1], blends_[m]);
}

size_t ShotGeometry::next_blend_end(double z) const {
    size_t m = 0;
    while (m < blends_.size() && !(z < blends_[m].end)) ++m;
    return m;
}

int ShotGeometry::blend_at(double z) const {
    const size_t m = next_blend_end(z);
    return m < blends_.size() && z >= blends_[m].start ? int(m) : -1;
}

int ShotGeometry::rig_at(double z) const {
    return blend_at(z) >= 0 ? -1 : int(std::min(next_blend_end(z), rigs_.size() - 1));
}

double ShotGeometry::parallax_at(double z) const {
    // Before blend m's start its curve continues as rig m's straight rays (blend_geometry.h).
    const size_t m = next_blend_end(z);
    return m < blends_.size() ? geometries_[m].composite_parallax(z)
                              : rigs_.back().parallax(camera_, z);
}

}  // namespace multirig
