// The camera a render's header records, read as OpenEXR defines it (docs/shot-file.md, "Cameras
// from the renders"), and the attributes multirig writes so that others can read its own.
//
// Conventions (OpenEXR's standard attributes):
// - worldToCamera (M44f): row vectors, p_camera = p_world * M, as Imath multiplies. Camera space
//   is left-handed: x right, y up, +z the viewing direction; its origin is the camera centre.
// - worldToNDC (M44f): p_ndc = p_world * M, divided by its w, z discarded. NDC (0, 0) is the
//   display window's upper-left corner, (1, 1) its lower-right, y down. multirig takes the
//   corners as the outer edges of the corner pixels (pixel x in [0, W), design.md 2): NDC x is
//   pixel x / W.
// - screenWindowWidth / screenWindowCenter: the display window's image on the z = 1 plane of
//   camera space (square pixels: the window is screenWindowWidth * H / W high). The defaults, 1
//   and (0, 0), are written by many programs without meaning them and are not read as a lens.
//
// Precedence, for the pose (where the camera is) and the lens (focal length, principal point)
// apart: the standard matrices; then the screen window (lens only, not at its defaults); then the
// vendor attributes (V-Ray: cameraTransform, cameraFocalLength, cameraAperture; Nuke:
// nuke/camera/matrix, nuke/camera/focal, nuke/camera/haperture); then multirig:* (focal_px, cx,
// cy, interaxial, hit_px). Vendor poses are converted to OpenEXR's convention here, so that every
// consumer sees one.
//
// Errors (Error(path, "<attribute>: ...")): an attribute of the wrong type, a matrix that is not
// finite, a worldToCamera that is singular or not a rigid motion, a projection that is not a
// pinhole camera looking along +z with square pixels.
#pragma once

#include <Imath/ImathMatrix.h>
#include <Imath/ImathVec.h>
#include <OpenEXR/ImfForward.h>

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

namespace multirig {

struct HeaderCamera {
    std::string path;
    int width = 0, height = 0;  ///< the display window

    /// World to camera in OpenEXR's convention (vendor poses converted), and the attribute it
    /// came from ("" when none).
    std::optional<Imath::M44d> world_to_camera;
    std::string pose_attribute;
    /// The pose's rounding at unit distance (a float matrix: 2^-24), for precision checks.
    double pose_epsilon = 0;

    /// The lens: focal length and this eye's principal point (pixels, design.md 2), and the
    /// attribute it came from ("" when none). cx, cy may be missing (a lens with no shift given).
    std::optional<double> focal_px, cx, cy;
    std::string lens_attribute;

    /// multirig:interaxial and multirig:hit_px (what multirig's own renderer wrote), if any.
    std::optional<double> interaxial, hit_px;

    bool has_camera() const { return world_to_camera.has_value() || focal_px.has_value(); }
    /// Camera centre in world space (needs world_to_camera).
    Imath::V3d centre() const;
    /// Camera axis `axis` (0 x, 1 y, 2 z: the viewing direction) in world space, unit length.
    Imath::V3d axis(int axis) const;
};

/// Reads the camera of `header` (the file `path`); see the banner. Never throws for a header
/// without camera attributes (has_camera() is then false).
HeaderCamera read_header_camera(const Imf::Header& header, const std::string& path);

/// The camera of every part of the file `path` (`multirig inspect`). Error(path, ...) for a file
/// OpenEXR cannot open.
std::vector<HeaderCamera> read_file_cameras(const std::string& path);

/// {"pose", "centre", "view", "focal_px", "cx", "cy", "lens", "interaxial", "hit_px"}, each
/// present when known.
nlohmann::json to_json(const HeaderCamera& camera);

/// The standard attributes of one camera, as multirig writes them (render_job, the composite's
/// outputs).
struct ExrCamera {
    Imath::M44f world_to_camera;
    Imath::M44f world_to_ndc;
    float screen_window_width = 1;
    Imath::V2f screen_window_center{0, 0};
};

/// The ExrCamera of a pinhole at `centre` looking along +z of world space (no rotation), focal
/// length f and principal point (cx, cy) in pixels of a W x H display window.
ExrCamera pinhole_exr_camera(const Imath::V3d& centre, double f, double cx, double cy, int W,
                             int H);

/// The standard attributes `header` holds, when it has both matrices as M44f (a render's camera,
/// to pass on to another part); nullopt otherwise.
std::optional<ExrCamera> exr_camera_of(const Imf::Header& header);

/// Puts `camera` into `header` (worldToCamera, worldToNDC, screenWindowWidth/Center).
void add_exr_camera(Imf::Header& header, const ExrCamera& camera);

}  // namespace multirig
