#include "multirig/blend/cast_ray_hit.h"

#include <algorithm>
#include <cstdio>
#include <tuple>

namespace multirig {

std::string CastRayHit::to_string() const {
    char buf[160];
    std::snprintf(buf, sizeof buf, "{side %d, slot %d, column %d, sample %llu, z [%.9g, %.9g)}",
                  int(side), int(slot), int(column), static_cast<unsigned long long>(sample),
                  double(z0), double(z1));
    return buf;
}

bool canonical_less(const CastRayHit& a, const CastRayHit& b) {
    return std::tie(a.z0, a.z1, a.side, a.slot, a.column, a.sample) <
           std::tie(b.z0, b.z1, b.side, b.slot, b.column, b.sample);
}

void sort_canonical(std::vector<CastRayHit>& hits) {
    std::sort(hits.begin(), hits.end(), canonical_less);
}

}  // namespace multirig
