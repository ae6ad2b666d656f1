// Reading flat (non-deep) EXR images whole, as float: for tests, previews and comparisons
// (multirig's inputs are deep; its flat outputs are read back by the tests and the demo).
#pragma once

#include <string>

#include "multirig/deep/flat_image.h"

namespace multirig {

/// Reads every half/float channel of a flat part: the first part, or the part whose `view`
/// attribute is `view` when given. Error(path, ...) when missing, damaged, deep, or no such view.
FlatImage read_flat_exr(const std::string& path, const std::string& view = "");

}  // namespace multirig
