// Reading a header's camera (io/header_camera.h) from headers built with OpenEXR's own API: the
// types OpenImageIO will not write (a standard name with another type), the screen window's
// formula, and the vendor conventions as their documentation states them.
#include <ImfFloatAttribute.h>
#include <ImfHeader.h>
#include <ImfMatrixAttribute.h>
#include <ImfStringAttribute.h>
#include <gtest/gtest.h>

#include "multirig/base/error.h"
#include "multirig/io/header_camera.h"

namespace multirig {
namespace {

Imf::Header header() { return Imf::Header(64, 28); }

std::string error_of(const Imf::Header& h) {
    try {
        read_header_camera(h, "x.exr");
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

TEST(HeaderCamera, AStandardNameOfAnotherTypeIsRefused) {
    Imf::Header h = header();
    h.insert("worldToCamera", Imf::FloatAttribute(3));
    EXPECT_EQ(error_of(h), "x.exr: worldToCamera: is of type float, not m44f");
    h = header();
    h.insert("worldToNDC", Imf::StringAttribute("1"));
    EXPECT_EQ(error_of(h), "x.exr: worldToNDC: is of type string, not m44f");
}

TEST(HeaderCamera, NoAttributesNoCamera) {
    const HeaderCamera c = read_header_camera(header(), "x.exr");
    EXPECT_FALSE(c.has_camera());  // the defaults 1 and (0, 0) are not a lens
}

// OpenEXR: the screen window is the display window's image on the z = 1 plane.
TEST(HeaderCamera, ScreenWindowGivesTheLens) {
    Imf::Header h = header();
    h.screenWindowWidth() = 0.5f;                           // f = 64 / 0.5 = 128
    h.screenWindowCenter() = Imath::V2f(0.125f, -0.0625f);  // cx = 32 - 16, cy = 14 - 8
    const HeaderCamera c = read_header_camera(h, "x.exr");
    EXPECT_EQ(c.lens_attribute, "screenWindowWidth");
    EXPECT_DOUBLE_EQ(*c.focal_px, 128);
    EXPECT_DOUBLE_EQ(*c.cx, 16);
    EXPECT_DOUBLE_EQ(*c.cy, 6);
}

// V-Ray's cameraTransform: camera to world for column vectors, the camera looking along -z;
// cameraFocalLength / cameraAperture in mm, the aperture horizontal.
TEST(HeaderCamera, VRayConvention) {
    Imf::Header h = header();
    Imath::M44f c2w;  // identity rotation, translation (1, 2, 3) in the last column
    c2w[0][3] = 1;
    c2w[1][3] = 2;
    c2w[2][3] = 3;
    h.insert("cameraTransform", Imf::M44fAttribute(c2w));
    h.insert("cameraFocalLength", Imf::FloatAttribute(36));
    h.insert("cameraAperture", Imf::FloatAttribute(24));
    const HeaderCamera c = read_header_camera(h, "x.exr");
    EXPECT_EQ(c.pose_attribute, "cameraTransform");
    EXPECT_EQ(c.centre(), Imath::V3d(1, 2, 3));
    EXPECT_EQ(c.axis(2), Imath::V3d(0, 0, -1));  // the view
    EXPECT_EQ(c.axis(0), Imath::V3d(1, 0, 0));
    EXPECT_DOUBLE_EQ(*c.focal_px, 36.0 / 24 * 64);
    EXPECT_FALSE(c.cx);
}

// Nuke's nuke/camera/* keys are strings (its Write node's metadata).
TEST(HeaderCamera, NukeConvention) {
    Imf::Header h = header();
    h.insert("nuke/camera/matrix",
             Imf::StringAttribute("[1, 0, 0, 5, 0, 1, 0, 0, 0, 0, 1, -2, 0, 0, 0, 1]"));
    h.insert("nuke/camera/focal", Imf::StringAttribute("50"));
    h.insert("nuke/camera/haperture", Imf::StringAttribute("25"));
    const HeaderCamera c = read_header_camera(h, "x.exr");
    EXPECT_EQ(c.centre(), Imath::V3d(5, 0, -2));
    EXPECT_EQ(c.axis(2), Imath::V3d(0, 0, -1));
    EXPECT_DOUBLE_EQ(*c.focal_px, 128);
    h.insert("nuke/camera/focal", Imf::StringAttribute("fifty"));
    EXPECT_EQ(error_of(h), "x.exr: nuke/camera/focal: 'fifty' is not a number");
}

TEST(HeaderCamera, AScalingMatrixIsNotARigidMotion) {
    Imf::Header h = header();
    Imath::M44f m;
    m[0][0] = 2;
    h.insert("worldToCamera", Imf::M44fAttribute(m));
    EXPECT_NE(error_of(h).find("worldToCamera: is not a rigid motion"), std::string::npos);
}

}  // namespace
}  // namespace multirig
