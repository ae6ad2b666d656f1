// Cameras, eyes and stereo rigs: the conventions of design.md section 2, in one place.
//
// Camera space: x right, y up, z forward along the shared viewing direction; origin at the rig
// centre shared by every rig. Camera e (Left = -1, Right = +1) of rig k sits at (e*b_k/2, 0, 0)
// and looks along +z. Pixel coordinates: column i covers x in [i, i+1), its ray goes through
// x = i + 0.5; row j counts downward (EXR), its ray through y = j + 0.5.
// Units: X, Y, z, interaxial in scene units; x, y, focal length, HIT and parallax in pixels.
#pragma once

#include <limits>
#include <string>

namespace multirig {

enum class Eye : int { Left = -1, Right = 1 };

inline int sign(Eye e) { return int(e); }
inline const char* to_string(Eye e) { return e == Eye::Left ? "left" : "right"; }
/// Index 0 for left, 1 for right (for arrays of two eyes).
inline int eye_index(Eye e) { return e == Eye::Left ? 0 : 1; }
inline Eye eye_at(int index) { return index == 0 ? Eye::Left : Eye::Right; }

struct Camera {
    int width = 0;         ///< W, display window width in pixels
    int height = 0;        ///< H
    double focal_px = 0;   ///< f, in pixels
    double cx = 0;         ///< principal point, pixels (W/2 unless given)
    double cy = 0;         ///< (H/2 unless given)

    /// dY/dz of the ray through pixel row coordinate y (y counts downward, Y up).
    double row_slope(double y) const { return (cy - y) / focal_px; }
    std::string to_string() const;
};

/// A rig's rendering volume (design.md 2, "Clipping planes"): planar depths [near, far), the
/// paper's near_k, far_k. The defaults, [0, inf), clip nothing.
struct ClipPlanes {
    double near = 0;
    double far = std::numeric_limits<double>::infinity();
    bool clips() const { return near > 0 || far < std::numeric_limits<double>::infinity(); }
};

struct Rig {
    std::string name;
    double interaxial = 0;  ///< b, scene units
    double hit_px = 0;      ///< h, horizontal image translation in pixels (h = f*b/zc)

    /// x of camera e's centre, scene units.
    double camera_x(Eye e) const { return sign(e) * interaxial / 2; }
    /// Pixel coordinate x of scene point (X, z) in camera e: cx + e*h/2 + f*(X - e*b/2)/z.
    double project(const Camera& cam, Eye e, double X, double z) const {
        return cam.cx + sign(e) * hit_px / 2 + cam.focal_px * (X - camera_x(e)) / z;
    }
    /// dX/dz of the ray of pixel coordinate x in camera e: (x - cx - e*h/2)/f.
    double ray_slope(const Camera& cam, Eye e, double x) const {
        return (x - cam.cx - sign(e) * hit_px / 2) / cam.focal_px;
    }
    /// X at depth z on the ray of pixel coordinate x in camera e: e*b/2 + slope*z.
    double ray_x(const Camera& cam, Eye e, double x, double z) const {
        return camera_x(e) + ray_slope(cam, e, x) * z;
    }
    /// Parallax p(z) = x_R - x_L = h - f*b/z, pixels.
    double parallax(const Camera& cam, double z) const {
        return hit_px - cam.focal_px * interaxial / z;
    }
    /// Depth of zero parallax (infinite when h == 0).
    double convergence(const Camera& cam) const;
    /// The HIT that puts zero parallax at depth zc (scene units): h = f*b/zc, pixels.
    double hit_for_convergence(const Camera& cam, double zc) const {
        return cam.focal_px * interaxial / zc;
    }
    std::string to_string() const;
};

}  // namespace multirig
