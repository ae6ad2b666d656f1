#include "multirig/base/error.h"

#include <cstdio>

#include "multirig/base/echoed.h"

namespace multirig {

std::string echoed(std::string_view value, size_t max_bytes) {
    // Appended piece by piece: GCC 12's -Wrestrict misreads the one-expression form.
    std::string s(1, '\'');
    s += printable(value.substr(0, max_bytes));
    if (value.size() <= max_bytes) return s += '\'';
    s += "...' (";
    s += std::to_string(value.size());
    return s += " bytes)";
}

std::string printable(std::string_view bytes) {
    std::string out;
    out.reserve(bytes.size());
    for (const char c : bytes) {
        const auto byte = static_cast<unsigned char>(c);
        if (byte >= 0x20 && byte < 0x7f) {
            out += c;
        } else {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02x", byte);
            out += hex;
        }
    }
    return out;
}

std::string format_number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

}  // namespace multirig
