#include "size_option.h"

#include <cctype>
#include <cmath>
#include <cstdlib>

#include "multirig/error.h"

namespace multirig::cli {

size_t parse_size(const std::string& text, const std::string& option) {
    char* end = nullptr;
    double v = std::strtod(text.c_str(), &end);
    std::string unit = end ? std::string(end) : "";
    double scale = 1;
    if (unit == "K" || unit == "k" || unit == "KiB")
        scale = 1024.0;
    else if (unit == "M" || unit == "m" || unit == "MiB")
        scale = 1024.0 * 1024;
    else if (unit == "G" || unit == "g" || unit == "GiB")
        scale = 1024.0 * 1024 * 1024;
    else if (!unit.empty() && unit != "B")
        throw Error(option, "'" + text + "' is not a size (like 4G, 512M, 64K)");
    if (end == text.c_str() || !std::isfinite(v) || v <= 0 || v * scale > 1e18)
        throw Error(option, "'" + text + "' is not a size (like 4G, 512M, 64K)");
    return size_t(v * scale);
}

}  // namespace multirig::cli
