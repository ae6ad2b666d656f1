// Attributes whose values are known only after a file's pixels are written (the stereo QC of a
// frame, pipeline/stereo_qc.h): the writer puts a placeholder double in the header when the file
// is opened (OpenEXR writes every header before the first chunk, and the chunk offsets depend on
// its size), and patch_exr_doubles overwrites the 8 bytes of each value in place once the file is
// complete, before it is renamed into place. The file's size and layout do not change.
#pragma once

#include <map>
#include <string>

namespace multirig {

/// Overwrites the value of every attribute of `numbers` in each header of the OpenEXR file open
/// for reading and writing at `fd` (single- or multi-part; every part's header that has it).
/// Error(path, ...) when the file is no OpenEXR file, a header is damaged, or a name of `numbers`
/// is in no header as a double.
void patch_exr_doubles(int fd, const std::string& path,
                       const std::map<std::string, double>& numbers);

}  // namespace multirig
