// Echoing a user's value in a message without echoing all of it.
#pragma once

#include <string>
#include <string_view>

namespace multirig {

/// A value the user gave, for a message: quoted, printable() (error.h) and cut to its first
/// `max_bytes` ("'12345...' (5000000 bytes)"), so that a 5 MB argument is not a 5 MB error line.
std::string echoed(std::string_view value, size_t max_bytes = 80);

}  // namespace multirig
