// Opening the files the project reads (shot, scene, rigs, stamps, logs, images) so that no name
// can hang or mislead it: a FIFO, a device or a folder given as a file is refused at once with
// "not a regular file" (the open never blocks: O_NONBLOCK, then fstat on what was opened), and a
// file that cannot be opened says why (permission denied, a symlink loop) instead of being taken
// for a damaged one.
#pragma once

#include <cstdint>
#include <string>

namespace multirig {

/// Opens `path` read-only and checks it is a regular file: Error(path, "not a regular file"),
/// Error(path, "cannot open file[: <reason>]"). Returns the descriptor (the caller closes it).
int open_regular_file(const std::string& path);

/// The whole of a regular file (open_regular_file) of at most `max_bytes`: a larger one is
/// Error(path, "larger than <N> MiB, the most <what> may be"), refused before it is read.
std::string read_regular_file(const std::string& path, uintmax_t max_bytes,
                              const std::string& what);

/// At most the last `max_bytes` of a regular file (the end of a log).
std::string read_regular_file_tail(const std::string& path, uintmax_t max_bytes);

}  // namespace multirig
