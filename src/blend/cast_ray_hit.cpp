#include "multirig/blend/cast_ray_hit.h"

#include <algorithm>
#include <cstdio>

namespace multirig {

std::string CastRayHit::to_string() const {
    char buf[160];
    std::snprintf(buf, sizeof buf, "{side %d, slot %d, column %d, sample %llu, z [%.9g, %.9g)}",
                  int(side), int(slot), int(column), static_cast<unsigned long long>(sample),
                  double(z0), double(z1));
    return buf;
}

void sort_canonical(std::vector<CastRayHit>& hits) {
    std::sort(hits.begin(), hits.end(), CanonicalLess{});
}

}  // namespace multirig
