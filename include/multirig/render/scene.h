// The procedural scene: what the deep renderer casts rays against (design.md section 6).
//
// Camera space of design.md 2 (x right, y up, z forward; scene units). Every object is analytic:
// - Plane: infinite, through `point` with `normal`, textured in plane coordinates (u, v):
//   u = (P - point) . u_axis, v = (P - point) . v_axis, where u_axis is the given "u_axis"
//   projected into the plane (default: world x projected, or world z when the normal is
//   nearly parallel to x) and v_axis = u_axis x normal. So the ground (normal +y) has u = x,
//   v = z, and a wall facing the camera (normal -z) has u = x, v = y.
// - Sphere, Box (axis-aligned, [min, max]): closed solids. A ray gets ONE sample where it enters
//   the solid (the opacity is the solid's, not per face); a ray starting inside gets none.
// - Volume (axis-aligned box, possibly infinite in x and y: a z-slab): homogeneous medium of
//   `density` (per scene unit of planar depth) and colour. See deep_renderer.h for its samples.
// Colours are linear RGB, not premultiplied; opacity in [0, 1]. Opacity 1 ends a ray.
// A Scene is immutable after construction and safe to share between threads.
#pragma once

#include <Imath/ImathVec.h>

#include <string>
#include <vector>

namespace multirig {

struct LineSegment {
    Imath::V2d a, b;  ///< end points in plane coordinates (u, v)
};

struct Texture {
    enum class Kind { Solid, Checker, Stripes, Lines };
    Kind kind = Kind::Solid;
    Imath::V3f color{0.5f};  ///< solid colour; checker/stripes first colour; lines base colour
    Imath::V3f color2{0.f};  ///< checker/stripes second colour; lines: the lines' colour
    double size = 1;         ///< checker square / stripe width, plane units
    bool stripes_along_v = false;  ///< stripes: false = bands change with u, true = with v
    double line_width = 0.1;       ///< lines: full width, plane units
    std::vector<LineSegment> segments;

    /// Colour at plane coordinates (u, v).
    Imath::V3f at(double u, double v) const;
};

struct SceneObject {
    enum class Kind { Plane, Sphere, Box, Volume };
    Kind kind = Kind::Sphere;
    std::string name;        ///< optional, for messages
    Imath::V3f color{0.5f};  ///< sphere, box, volume
    float opacity = 1;       ///< plane, sphere, box
    // Plane
    Imath::V3d point{0.0}, normal{0, 1, 0}, u_axis{1, 0, 0}, v_axis{0, 0, 1};
    Texture texture;
    // Sphere
    Imath::V3d center{0.0};
    double radius = 1;
    // Box, Volume (a z-slab has -inf/+inf in x and y)
    Imath::V3d min{0.0}, max{0.0};
    // Volume
    double density = 0;  ///< extinction per scene unit of planar depth (z)

    bool is_volume() const { return kind == Kind::Volume; }
    /// Colour of a surface at world point p (plane textures; otherwise `color`).
    Imath::V3f surface_color(const Imath::V3d& p) const;
};

struct Scene {
    std::string name;
    std::vector<SceneObject> objects;  ///< object id = index

    bool has_volumes() const;
};

/// `scene` moved by `offset` (every object; textures move with their planes): the scene in the
/// camera space of a rig centre at -offset (a camera move).
Scene translated(const Scene& scene, const Imath::V3d& offset);

/// Plane axes from a normal and an optional u hint (zero vector: the default rule above).
/// Normalizes `normal`; returns false if it is (nearly) zero or the hint is parallel to it.
bool make_plane_axes(Imath::V3d& normal, const Imath::V3d& u_hint, Imath::V3d& u_axis,
                     Imath::V3d& v_axis);

}  // namespace multirig
