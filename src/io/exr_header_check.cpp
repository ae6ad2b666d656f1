#include "multirig/io/exr_header_check.h"

#include "multirig/io/exr_core_file.h"

namespace multirig {

void check_exr_headers(const std::string& path) { const ExrCoreFile file(path); }

}  // namespace multirig
