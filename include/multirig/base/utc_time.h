// Wall-clock times as people and logs write them: ISO 8601 in UTC with milliseconds
// ("2024-05-01T10:20:30.123Z"), the form stamps, farm submissions and the report share.
#pragma once

#include <chrono>
#include <string>

namespace multirig {

std::string utc_time_text(
    std::chrono::system_clock::time_point t = std::chrono::system_clock::now());

}  // namespace multirig
