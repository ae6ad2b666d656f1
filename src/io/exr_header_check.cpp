#include "multirig/io/exr_header_check.h"

#include <OpenEXR/openexr.h>

#include <cstdio>

#include "multirig/base/error.h"

namespace multirig {
namespace {

// Names and types in the core's messages are bytes of the file: no control byte may reach a
// terminal.
std::string escaped(const char* text) {
    std::string out;
    for (const char* c = text; *c; ++c) {
        const auto byte = static_cast<unsigned char>(*c);
        if (byte >= 0x20 && byte < 0x7f) {
            out += *c;
        } else {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02x", byte);
            out += hex;
        }
    }
    return out;
}

// The core reports each problem it meets; the first is the cause, the rest follow from it.
void keep_first_message(exr_const_context_t context, exr_result_t, const char* message) {
    void* user = nullptr;
    exr_get_user_data(context, &user);
    auto* first = static_cast<std::string*>(user);
    if (first && first->empty() && message) *first = escaped(message);
}

}  // namespace

void check_exr_headers(const std::string& path) {
    std::string first;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = keep_first_message;
    init.user_data = &first;
    init.flags |= EXR_CONTEXT_FLAG_STRICT_HEADER;
    exr_context_t context = nullptr;
    const exr_result_t result = exr_start_read(&context, path.c_str(), &init);
    if (context) exr_finish(&context);
    if (result == EXR_ERR_SUCCESS) return;
    if (first.empty()) first = exr_get_default_error_message(result);
    throw Error(path, "cannot read: " + first);
}

}  // namespace multirig
