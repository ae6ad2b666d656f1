// multirig.Shot: a parsed shot plus the JSON it was parsed from (to_dict, and the second parse
// with the camera from the renders' headers).
#pragma once

#include <memory>

#include "bindings.h"
#include "multirig/pipeline/shot.h"

namespace multirig::python {

struct PyShot {
    nlohmann::json source;  ///< what was loaded, as given
    Shot shot;              ///< parsed; camera absent when it comes from the headers
    bool from_file = false; ///< Shot.load (frame stamps record the shot file; a dict has none)

    static std::shared_ptr<PyShot> load(const std::string& path);
    /// The shot with its camera: its own, or the one in `frame`'s first input header.
    Shot with_camera(int frame) const;
};

/// A Shot, or a shot file name (loaded).
std::shared_ptr<PyShot> shot_arg(py::handle h, const std::string& where);

}  // namespace multirig::python
