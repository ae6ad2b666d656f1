#include "multirig/stereo/camera.h"

#include <limits>
#include <sstream>

namespace multirig {

std::string Camera::to_string() const {
    std::ostringstream s;
    s << "Camera{" << width << "x" << height << ", f=" << focal_px << "px, c=(" << cx << ", " << cy
      << ")}";
    return s.str();
}

double Rig::convergence(const Camera& cam) const {
    if (hit_px == 0) return std::numeric_limits<double>::infinity();
    return cam.focal_px * interaxial / hit_px;
}

std::string Rig::to_string() const {
    std::ostringstream s;
    s << "Rig{" << name << ", b=" << interaxial << ", h=" << hit_px << "px}";
    return s.str();
}

}  // namespace multirig
