#include "multirig/render/scene.h"

#include <algorithm>
#include <cmath>

namespace multirig {

namespace {
double distance_sq_to_segment(const Imath::V2d& p, const LineSegment& s) {
    Imath::V2d d = s.b - s.a;
    double len2 = d.length2();
    double t = len2 > 0 ? ((p - s.a) ^ d) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    return (p - (s.a + d * t)).length2();
}
// Whether floor(x) is odd, for every double: casting floor(x) to an integer to test its low bit
// is undefined past 2^63 (a scene's far-off plane point), and a NaN or infinite x (a size of 0)
// counts as odd.
bool floor_is_odd(double x) { return std::fmod(std::floor(x), 2.0) != 0.0; }
}  // namespace

Imath::V3f Texture::at(double u, double v) const {
    switch (kind) {
        case Kind::Solid:
            return color;
        case Kind::Checker: {
            return floor_is_odd(u / size) != floor_is_odd(v / size) ? color2 : color;
        }
        case Kind::Stripes: {
            return floor_is_odd((stripes_along_v ? v : u) / size) ? color2 : color;
        }
        case Kind::Lines: {
            double r2 = line_width * line_width / 4;
            Imath::V2d p(u, v);
            for (const auto& s : segments)
                if (distance_sq_to_segment(p, s) <= r2) return color2;
            return color;
        }
    }
    return color;
}

Imath::V3f SceneObject::surface_color(const Imath::V3d& p) const {
    if (kind != Kind::Plane) return color;
    Imath::V3d d = p - point;
    return texture.at(d ^ u_axis, d ^ v_axis);
}

bool Scene::has_volumes() const {
    for (const auto& o : objects)
        if (o.is_volume()) return true;
    return false;
}

bool make_plane_axes(Imath::V3d& normal, const Imath::V3d& u_hint, Imath::V3d& u_axis,
                     Imath::V3d& v_axis) {
    double len = normal.length();
    if (!(len > 1e-12)) return false;
    normal /= len;
    Imath::V3d hint = u_hint;
    if (hint.length2() == 0) {
        hint = Imath::V3d(1, 0, 0);
        if (std::abs(normal.x) > 0.9) hint = Imath::V3d(0, 0, 1);
    }
    Imath::V3d u = hint - normal * (hint ^ normal);
    double ul = u.length();
    if (!(ul > 1e-9 * hint.length())) return false;
    u_axis = u / ul;
    v_axis = u_axis % normal;
    return true;
}

Scene translated(const Scene& scene, const Imath::V3d& offset) {
    Scene out = scene;
    for (SceneObject& o : out.objects) {
        o.point += offset;
        o.center += offset;
        o.min += offset;  // an infinite bound (a z-slab's x, y) stays infinite
        o.max += offset;
    }
    return out;
}

}  // namespace multirig
