// A stereo rig as its two renders' headers record it (io/header_camera.h), for the rigs the
// method is defined for: parallel, with off-axis shift (design.md 2).
//
// - interaxial: the distance between the two camera centres (scene units);
// - HIT: the right eye's principal point minus the left's, cx_R - cx_L (pixels): the off-axis
//   shift, since x = cx + e*h/2 + f*(X - e*b/2)/z puts eye e's principal point at cx + e*h/2;
// - focal length: the projection's (both eyes the same), the pair's principal point the mean.
//
// Refused (Error(where, ...), one line naming the figure): viewing directions more than 0.01
// degrees apart (toe-in) or rolled against each other, a baseline not along the camera's x axis
// (more than 0.01 degrees off) or pointing left, eyes with different focal lengths, image sizes
// or vertical principal points, two eyes at one point (or closer than 1000 roundings of their
// matrices at their distance from the origin: a translation of 1e30 in a float matrix), a pose
// on one eye only.
#pragma once

#include <Imath/ImathVec.h>

#include <optional>
#include <string>

#include "multirig/io/header_camera.h"

namespace multirig {

/// The largest angle (degrees) between the eyes' directions that is still parallel.
inline constexpr double kParallelDegrees = 0.01;

struct EyePair {
    std::optional<double> interaxial;  ///< scene units (a pose or multirig:interaxial)
    std::optional<double> hit_px;      ///< principal points, else multirig:hit_px
    std::optional<double> focal_px;    ///< the lens, both eyes
    std::optional<double> cx, cy;      ///< the pair's principal point (the mean of the eyes')
    /// The rig centre (mean of the camera centres) and its axes in world space, with a pose.
    std::optional<Imath::V3d> centre, x_axis, view;
    int width = 0, height = 0;
    /// Where the interaxial came from: "worldToCamera of a.exr, b.exr" ("" when none), and the
    /// lens: "worldToNDC of a.exr, b.exr".
    std::string pose_source, lens_source;
};

/// The rig of `left` and `right` (see the banner). `where` names the rig and the frame, e.g.
/// "shot.json: rigs[1] (bg), frame 1042".
EyePair read_eye_pair(const HeaderCamera& left, const HeaderCamera& right,
                      const std::string& where);

/// The angle between two directions, degrees.
double angle_degrees(const Imath::V3d& a, const Imath::V3d& b);

}  // namespace multirig
