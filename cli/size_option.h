// Memory sizes on the command line: "4G", "512M", "64K", "1000" (bytes); binary units.
#pragma once

#include <cstddef>
#include <string>

namespace multirig::cli {

/// Error(option, ...) when the text is not a size.
size_t parse_size(const std::string& text, const std::string& option);

}  // namespace multirig::cli
