#include "multirig/stereo/eye_pair.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "multirig/base/error.h"

namespace multirig {

namespace {

std::string file_name(const std::string& path) {
    return std::filesystem::path(path).filename().string();
}

std::string source(const std::string& attribute, const HeaderCamera& l, const HeaderCamera& r) {
    return attribute + " of " + file_name(l.path) + ", " + file_name(r.path);
}

// Relative difference of two positive values.
double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(a), std::abs(b)); }

void check_sizes(const HeaderCamera& l, const HeaderCamera& r, const std::string& where) {
    if (l.width != r.width || l.height != r.height)
        throw Error(where, "the eyes' images differ in size: " + std::to_string(l.width) + "x" +
                               std::to_string(l.height) + " (" + file_name(l.path) + ") and " +
                               std::to_string(r.width) + "x" + std::to_string(r.height) + " (" +
                               file_name(r.path) + ")");
}

void read_lens(const HeaderCamera& l, const HeaderCamera& r, const std::string& where,
               EyePair& p) {
    if (!l.focal_px && !r.focal_px) return;
    if (!l.focal_px || !r.focal_px)
        throw Error(where, "only " + file_name((l.focal_px ? l : r).path) +
                               " carries a focal length (" + (l.focal_px ? l : r).lens_attribute +
                               ")");
    p.lens_source = source(l.lens_attribute, l, r);
    if (relative(*l.focal_px, *r.focal_px) > 1e-5)
        throw Error(where, "the eyes' focal lengths differ: " + format_number(*l.focal_px) +
                               " px and " + format_number(*r.focal_px) + " px (" + p.lens_source +
                               ")");
    p.focal_px = (*l.focal_px + *r.focal_px) / 2;
    if (l.cy && r.cy) {
        if (std::abs(*l.cy - *r.cy) > 0.01)
            throw Error(where, "the eyes' vertical principal points differ: " +
                                   format_number(*l.cy) + " px and " + format_number(*r.cy) +
                                   " px (vertical shift; " + p.lens_source + ")");
        p.cy = (*l.cy + *r.cy) / 2;
    }
    if (l.cx && r.cx) {
        p.cx = (*l.cx + *r.cx) / 2;
        p.hit_px = *r.cx - *l.cx;
    }
}

// The baseline's length, checked against the matrices' precision at the cameras' distance.
double check_baseline_length(const Imath::V3d& b, const HeaderCamera& l, const HeaderCamera& r,
                             const std::string& where, const std::string& src) {
    const double length = b.length();
    if (length == 0) throw Error(where, "both eyes are at one point (" + src + ")");
    const double far = std::max(l.centre().length(), r.centre().length());
    const double rounding = std::max(l.pose_epsilon, r.pose_epsilon) * far;
    if (!std::isfinite(length) || length < 1000 * rounding)
        throw Error(where, "the eyes are " + format_number(length) + " apart at " +
                               format_number(far) +
                               " from the origin: below what the matrices hold there (" +
                               format_number(rounding) + "; " + src + ")");
    return length;
}

void read_pose(const HeaderCamera& l, const HeaderCamera& r, const std::string& where,
               EyePair& p) {
    if (!l.world_to_camera && !r.world_to_camera) return;
    if (!l.world_to_camera || !r.world_to_camera)
        throw Error(where, "only " + file_name((l.world_to_camera ? l : r).path) +
                               " carries a camera pose (" +
                               (l.world_to_camera ? l : r).pose_attribute + ")");
    p.pose_source = source(l.pose_attribute, l, r);
    const double toe = angle_degrees(l.axis(2), r.axis(2));
    if (toe > kParallelDegrees)
        throw Error(where, "toe-in: the eyes' viewing directions differ by " +
                               format_number(toe) + " degrees (more than " +
                               format_number(kParallelDegrees) + "; only parallel rigs with "
                               "off-axis shift are composited; " + p.pose_source + ")");
    const double roll = angle_degrees(l.axis(0), r.axis(0));
    if (roll > kParallelDegrees)
        throw Error(where, "the eyes are rolled " + format_number(roll) +
                               " degrees against each other (more than " +
                               format_number(kParallelDegrees) + "; " + p.pose_source + ")");
    const Imath::V3d b = r.centre() - l.centre();
    const double length = check_baseline_length(b, l, r, where, p.pose_source);
    const double along = b.dot(l.axis(0));
    const double off = angle_degrees(b, l.axis(0));
    if (along <= 0)
        throw Error(where, "the right eye is left of the left eye (baseline " +
                               format_number(along) + " along the camera's x; " + p.pose_source + ")");
    if (off > kParallelDegrees)
        throw Error(where, "the baseline is " + format_number(off) +
                               " degrees off the camera's x axis (more than " +
                               format_number(kParallelDegrees) + "; " + p.pose_source + ")");
    p.interaxial = length;
    p.centre = (l.centre() + r.centre()) / 2;
    p.x_axis = l.axis(0);
    p.view = l.axis(2);
}

}  // namespace

double angle_degrees(const Imath::V3d& a, const Imath::V3d& b) {
    // atan2 of the cross and dot products: exact near 0, where acos of the dot is not.
    const double s = (a % b).length(), c = a.dot(b);
    return std::atan2(s, c) * 180 / std::numbers::pi;
}

EyePair read_eye_pair(const HeaderCamera& l, const HeaderCamera& r, const std::string& where) {
    EyePair p;
    check_sizes(l, r, where);
    p.width = l.width;
    p.height = l.height;
    read_lens(l, r, where, p);
    read_pose(l, r, where, p);
    // multirig's own attributes, last in precedence.
    if (!p.interaxial && l.interaxial && r.interaxial) {
        p.interaxial = *l.interaxial;
        p.pose_source = source("multirig:interaxial", l, r);
    }
    if (!p.hit_px && l.hit_px && r.hit_px) p.hit_px = *l.hit_px;
    if (p.interaxial && !(*p.interaxial > 0))
        throw Error(where, "interaxial " + format_number(*p.interaxial) + " must be > 0 (" +
                               p.pose_source + ")");
    return p;
}

}  // namespace multirig
