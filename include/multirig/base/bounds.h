// Half-open integer pixel rectangles.
//
// OpenEXR's Box2i is inclusive (max is the last pixel); everything in multirig is half-open,
// [x0, x1) x [y0, y1). The one conversion lives in the EXR reader/writer (exr_box.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>

namespace multirig {

struct Bounds {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;

    int width() const { return std::max(0, x1 - x0); }
    int height() const { return std::max(0, y1 - y0); }
    bool empty() const { return x1 <= x0 || y1 <= y0; }
    size_t area() const { return size_t(width()) * size_t(height()); }
    bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
    bool operator==(const Bounds&) const = default;

    Bounds intersect(const Bounds& o) const {
        return {std::max(x0, o.x0), std::max(y0, o.y0), std::min(x1, o.x1), std::min(y1, o.y1)};
    }
    /// Smallest bounds holding both (an empty side is ignored).
    Bounds unite(const Bounds& o) const {
        if (empty()) return o;
        if (o.empty()) return *this;
        return {std::min(x0, o.x0), std::min(y0, o.y0), std::max(x1, o.x1), std::max(y1, o.y1)};
    }
    std::string to_string() const {
        // Built with += (GCC 12 warns falsely about -Wrestrict on a chain of operator+).
        std::string s = "[";
        s += std::to_string(x0);
        s += ",";
        s += std::to_string(x1);
        s += ")x[";
        s += std::to_string(y0);
        s += ",";
        s += std::to_string(y1);
        s += ")";
        return s;
    }
};

}  // namespace multirig
