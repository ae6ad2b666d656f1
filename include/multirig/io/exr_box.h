// The one conversion between OpenEXR's inclusive Imath::Box2i and multirig's half-open Bounds.
//
// Box2i{min, max} holds pixels min..max inclusive; Bounds{x0, y0, x1, y1} holds [x0, x1) x
// [y0, y1). An empty Bounds maps to a Box2i with max < min (OpenEXR's "empty box").
#pragma once

#include <Imath/ImathBox.h>

#include "multirig/base/bounds.h"

namespace multirig {

inline Bounds to_bounds(const Imath::Box2i& b) {
    return {b.min.x, b.min.y, b.max.x + 1, b.max.y + 1};
}

inline Imath::Box2i to_box(const Bounds& b) {
    return Imath::Box2i(Imath::V2i(b.x0, b.y0), Imath::V2i(b.x1 - 1, b.y1 - 1));
}

}  // namespace multirig
