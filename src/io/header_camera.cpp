#include "multirig/io/header_camera.h"

#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfHeader.h>
#include <ImfMultiPartInputFile.h>
#include <ImfMatrixAttribute.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>

#include <unistd.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <cstdlib>
#include <sstream>

#include "multirig/base/error.h"
#include "multirig/base/regular_file.h"

namespace multirig {

namespace {

constexpr double kFloatEpsilon = 5.9604644775390625e-8;   // 2^-24
constexpr double kDoubleEpsilon = 1.1102230246251565e-16;  // 2^-53
// How far from a rotation a worldToCamera's 3x3 part may be (float matrices hold 1e-7).
constexpr double kRigidTolerance = 1e-5;

const Imf::Attribute* find(const Imf::Header& h, const char* name) {
    const auto it = h.find(name);
    return it == h.end() ? nullptr : &it.attribute();
}

[[noreturn]] void wrong_type(const std::string& path, const char* name, const Imf::Attribute& a,
                             const char* expected) {
    throw Error(path, std::string(name) + ": is of type " + printable(a.typeName()) + ", not " +
                          expected);
}

// A matrix attribute (M44f or M44d), checked finite; nullopt when absent.
std::optional<Imath::M44d> matrix(const Imf::Header& h, const char* name, const std::string& path,
                                  double* epsilon) {
    const Imf::Attribute* a = find(h, name);
    if (!a) return std::nullopt;
    Imath::M44d m;
    if (auto* f = dynamic_cast<const Imf::M44fAttribute*>(a)) {
        m = Imath::M44d(f->value());
        if (epsilon) *epsilon = kFloatEpsilon;
    } else if (auto* d = dynamic_cast<const Imf::M44dAttribute*>(a)) {
        m = d->value();
        if (epsilon) *epsilon = kDoubleEpsilon;
    } else {
        wrong_type(path, name, *a, "m44f");
    }
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            if (!std::isfinite(m[r][c]))
                throw Error(path, std::string(name) + ": is not finite (element [" +
                                      std::to_string(r) + "][" + std::to_string(c) + "] is " +
                                      format_number(m[r][c]) + ")");
    return m;
}

// A number attribute: float or double (and, for Nuke's keys, a string holding a number).
std::optional<double> number(const Imf::Header& h, const char* name, const std::string& path,
                             bool text_too = false) {
    const Imf::Attribute* a = find(h, name);
    if (!a) return std::nullopt;
    double v = 0;
    if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(a)) {
        v = f->value();
    } else if (auto* d = dynamic_cast<const Imf::DoubleAttribute*>(a)) {
        v = d->value();
    } else if (auto* s = dynamic_cast<const Imf::StringAttribute*>(a); s && text_too) {
        char* end = nullptr;
        v = std::strtod(s->value().c_str(), &end);
        if (end == s->value().c_str() || *end != '\0')
            throw Error(path, std::string(name) + ": '" + printable(s->value()) +
                                  "' is not a number");
    } else {
        wrong_type(path, name, *a, text_too ? "float (or a string holding a number)" : "float");
    }
    if (!std::isfinite(v))
        throw Error(path, std::string(name) + ": is not finite (" + format_number(v) + ")");
    return v;
}

// Nuke's nuke/camera/matrix: 16 numbers, "[a, b, ...]", row-major.
std::optional<Imath::M44d> nuke_matrix(const Imf::Header& h, const std::string& path) {
    const char* name = "nuke/camera/matrix";
    const Imf::Attribute* a = find(h, name);
    if (!a) return std::nullopt;
    auto* s = dynamic_cast<const Imf::StringAttribute*>(a);
    if (!s) wrong_type(path, name, *a, "string (16 numbers)");
    std::string text = s->value();
    for (char& c : text)
        if (c == '[' || c == ']' || c == ',') c = ' ';
    std::istringstream in(text);
    Imath::M44d m;
    for (int k = 0; k < 16; ++k)
        if (!(in >> m[k / 4][k % 4]) || !std::isfinite(m[k / 4][k % 4]))
            throw Error(path, std::string(name) + ": is not 16 finite numbers");
    std::string rest;
    if (in >> rest) throw Error(path, std::string(name) + ": is not 16 finite numbers");
    return m;
}

// A camera-to-world matrix for column vectors (translation in the last column) of a camera
// looking along -z (V-Ray, Nuke) -> OpenEXR's worldToCamera (row vectors, +z the view).
Imath::M44d from_column_camera_to_world(const Imath::M44d& c2w) {
    Imath::M44d flip;
    flip[2][2] = -1;
    return c2w.transposed().inverse() * flip;
}

void check_rigid(const Imath::M44d& m, const char* name, const std::string& path) {
    // The rotation part's determinant: a far translation (1e30) must not make the whole
    // matrix's cofactors overflow into "singular".
    const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                       m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                       m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if (det == 0 || !std::isfinite(det)) throw Error(path, std::string(name) + ": is singular");
    double worst = std::abs(m[0][3]) + std::abs(m[1][3]) + std::abs(m[2][3]) +
                   std::abs(m[3][3] - 1);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            double dot = 0;
            for (int k = 0; k < 3; ++k) dot += m[r][k] * m[c][k];
            worst = std::max(worst, std::abs(dot - (r == c ? 1.0 : 0.0)));
        }
    if (worst > kRigidTolerance)
        throw Error(path, std::string(name) +
                              ": is not a rigid motion (a rotation and a translation: it scales, "
                              "shears or projects, by " +
                              format_number(worst) + ")");
}

void read_pose(const Imf::Header& h, HeaderCamera& c) {
    double eps = kFloatEpsilon;
    if (auto m = matrix(h, "worldToCamera", c.path, &eps)) {
        c.world_to_camera = *m;
        c.pose_attribute = "worldToCamera";
    } else if (auto v = matrix(h, "cameraTransform", c.path, &eps)) {
        check_rigid(v->transposed(), "cameraTransform", c.path);
        c.world_to_camera = from_column_camera_to_world(*v);
        c.pose_attribute = "cameraTransform";
    } else if (auto n = nuke_matrix(h, c.path)) {
        check_rigid(n->transposed(), "nuke/camera/matrix", c.path);
        c.world_to_camera = from_column_camera_to_world(*n);
        c.pose_attribute = "nuke/camera/matrix";
        eps = kFloatEpsilon;
    }
    if (!c.world_to_camera) return;
    check_rigid(*c.world_to_camera, c.pose_attribute.c_str(), c.path);
    c.pose_epsilon = eps;
}

// worldToNDC through the pose: camera -> NDC must be a pinhole looking along +z.
void lens_from_ndc(const Imath::M44d& w2n, HeaderCamera& c) {
    const char* name = "worldToNDC";
    if (!c.world_to_camera)
        throw Error(c.path, std::string(name) + ": given without a camera pose (worldToCamera)");
    const Imath::M44d p = c.world_to_camera->inverse() * w2n;
    const double w = p[2][3];
    if (w == 0 || !std::isfinite(w))
        throw Error(c.path, std::string(name) + ": is singular (its w does not grow with depth)");
    const double fx = c.width * p[0][0] / w, fy = -c.height * p[1][1] / w;
    const double skew = std::abs(p[0][1]) + std::abs(p[1][0]), scale = std::abs(p[0][0]);
    if (!(fx > 0) || std::abs(p[0][3] / w) + std::abs(p[1][3] / w) > 1e-6 ||
        skew > 1e-5 * scale)
        throw Error(c.path, std::string(name) +
                                ": is not a pinhole camera looking along +z of worldToCamera");
    if (std::abs(fy - fx) > 1e-5 * fx)
        throw Error(c.path, std::string(name) + ": focal lengths " + format_number(fx) + " px (x) and " +
                                format_number(fy) + " px (y) differ: multirig needs square pixels");
    c.focal_px = fx;
    c.cx = c.width * p[2][0] / w;
    c.cy = c.height * p[2][1] / w;
    c.lens_attribute = name;
}

// The screen window (OpenEXR: the display window's image on the z = 1 plane), unless it holds
// the defaults 1 and (0, 0).
bool lens_from_screen_window(const Imf::Header& h, HeaderCamera& c) {
    const auto width = number(h, "screenWindowWidth", c.path);
    Imath::V2d centre(0, 0);
    if (const Imf::Attribute* a = find(h, "screenWindowCenter")) {
        auto* v = dynamic_cast<const Imf::V2fAttribute*>(a);
        if (!v) wrong_type(c.path, "screenWindowCenter", *a, "v2f");
        centre = Imath::V2d(v->value());
        if (!std::isfinite(centre.x) || !std::isfinite(centre.y))
            throw Error(c.path, "screenWindowCenter: is not finite");
    }
    if (!width || (*width == 1 && centre == Imath::V2d(0, 0))) return false;
    if (!(*width > 0)) throw Error(c.path, "screenWindowWidth: must be > 0, not " + format_number(*width));
    c.focal_px = c.width / *width;
    c.cx = c.width / 2.0 - *c.focal_px * centre.x;
    c.cy = c.height / 2.0 + *c.focal_px * centre.y;
    c.lens_attribute = "screenWindowWidth";
    return true;
}

// A focal length and a horizontal aperture in mm (V-Ray, Nuke): no principal point.
bool lens_from_mm(const Imf::Header& h, HeaderCamera& c, const char* focal, const char* aperture,
                  bool text) {
    const auto f = number(h, focal, c.path, text), a = number(h, aperture, c.path, text);
    if (!f && !a) return false;
    if (!f || !a)
        throw Error(c.path, std::string(f ? aperture : focal) + ": missing beside " +
                                (f ? focal : aperture));
    if (!(*f > 0) || !(*a > 0))
        throw Error(c.path, std::string(focal) + ", " + aperture + ": must be > 0 (mm)");
    c.focal_px = *f / *a * c.width;
    c.lens_attribute = focal;
    return true;
}

void read_multirig(const Imf::Header& h, HeaderCamera& c) {
    c.interaxial = number(h, "multirig:interaxial", c.path);
    c.hit_px = number(h, "multirig:hit_px", c.path);
    if (c.focal_px) return;
    c.focal_px = number(h, "multirig:focal_px", c.path);
    if (!c.focal_px) return;
    if (!(*c.focal_px > 0)) throw Error(c.path, "multirig:focal_px: must be > 0");
    c.lens_attribute = "multirig:focal_px";
    c.cx = number(h, "multirig:cx", c.path);
    c.cy = number(h, "multirig:cy", c.path);
    // multirig:cx is the rig's centre; this eye's principal point is shifted by half the HIT.
    const auto* eye = dynamic_cast<const Imf::StringAttribute*>(find(h, "multirig:eye"));
    if (c.cx && c.hit_px && eye)
        *c.cx += (eye->value() == "left" ? -0.5 : eye->value() == "right" ? 0.5 : 0) * *c.hit_px;
}

}  // namespace

Imath::V3d HeaderCamera::centre() const {
    const Imath::M44d inv = world_to_camera->inverse();
    return {inv[3][0], inv[3][1], inv[3][2]};
}

Imath::V3d HeaderCamera::axis(int a) const {
    const Imath::M44d inv = world_to_camera->inverse();
    return Imath::V3d(inv[a][0], inv[a][1], inv[a][2]).normalized();
}

HeaderCamera read_header_camera(const Imf::Header& h, const std::string& path) {
    HeaderCamera c;
    c.path = path;
    const Imath::Box2i& dw = h.displayWindow();
    c.width = dw.max.x - dw.min.x + 1;
    c.height = dw.max.y - dw.min.y + 1;
    read_pose(h, c);
    if (auto n = matrix(h, "worldToNDC", path, nullptr))
        lens_from_ndc(*n, c);
    else if (!lens_from_screen_window(h, c) &&
             !lens_from_mm(h, c, "cameraFocalLength", "cameraAperture", false))
        lens_from_mm(h, c, "nuke/camera/focal", "nuke/camera/haperture", true);
    read_multirig(h, c);
    return c;
}

std::vector<HeaderCamera> read_file_cameras(const std::string& path) {
    std::vector<HeaderCamera> out;
    ::close(open_regular_file(path));  // a FIFO or a folder is refused before OpenEXR opens it
    try {
        Imf::MultiPartInputFile file(path.c_str());
        for (int p = 0; p < file.parts(); ++p) out.push_back(read_header_camera(file.header(p), path));
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(path, std::string("cannot read: ") + printable(e.what()));
    }
    return out;
}

nlohmann::json to_json(const HeaderCamera& c) {
    nlohmann::json j = nlohmann::json::object();
    if (c.world_to_camera) {
        const Imath::V3d o = c.centre(), v = c.axis(2);
        j["pose"] = c.pose_attribute;
        j["centre"] = {o.x, o.y, o.z};
        j["view"] = {v.x, v.y, v.z};
    }
    if (c.focal_px) {
        j["lens"] = c.lens_attribute;
        j["focal_px"] = *c.focal_px;
    }
    if (c.cx) j["cx"] = *c.cx;
    if (c.cy) j["cy"] = *c.cy;
    if (c.interaxial) j["interaxial"] = *c.interaxial;
    if (c.hit_px) j["hit_px"] = *c.hit_px;
    return j;
}

ExrCamera pinhole_exr_camera(const Imath::V3d& centre, double f, double cx, double cy, int W,
                             int H) {
    Imath::M44d w2c;  // identity rotation: camera axes are world axes
    w2c[3][0] = -centre.x;
    w2c[3][1] = -centre.y;
    w2c[3][2] = -centre.z;
    // Camera -> NDC for row vectors: x_ndc = (f X + cx Z) / (W Z), y_ndc = (cy Z - f Y) / (H Z),
    // z_ndc = 1 / Z (kept so that the matrix is invertible).
    Imath::M44d k(0, 0, 0, 0,  //
                  0, 0, 0, 0,  //
                  0, 0, 0, 1,  //
                  0, 0, 1, 0);
    k[0][0] = f / W;
    k[1][1] = -f / H;
    k[2][0] = cx / W;
    k[2][1] = cy / H;
    ExrCamera out;
    out.world_to_camera = Imath::M44f(w2c);
    out.world_to_ndc = Imath::M44f(w2c * k);
    out.screen_window_width = float(W / f);
    out.screen_window_center = Imath::V2f(float((W / 2.0 - cx) / f), float((cy - H / 2.0) / f));
    return out;
}

std::optional<ExrCamera> exr_camera_of(const Imf::Header& h) {
    const auto* w2c = h.findTypedAttribute<Imf::M44fAttribute>("worldToCamera");
    const auto* w2n = h.findTypedAttribute<Imf::M44fAttribute>("worldToNDC");
    if (!w2c || !w2n) return std::nullopt;
    ExrCamera c;
    c.world_to_camera = w2c->value();
    c.world_to_ndc = w2n->value();
    c.screen_window_width = h.screenWindowWidth();
    c.screen_window_center = h.screenWindowCenter();
    return c;
}

void add_exr_camera(Imf::Header& header, const ExrCamera& camera) {
    header.insert("worldToCamera", Imf::M44fAttribute(camera.world_to_camera));
    header.insert("worldToNDC", Imf::M44fAttribute(camera.world_to_ndc));
    header.screenWindowWidth() = camera.screen_window_width;
    header.screenWindowCenter() = camera.screen_window_center;
}

}  // namespace multirig
