// A guard in front of OpenEXR's C++ library: a file's headers are validated first by OpenEXR's
// core C library (openexr.h) in its strict mode, which checks every attribute's size against its
// type and against the file before anything is allocated.
//
// Why: OpenEXR 3.1's C++ Header::readFrom trusts the sizes a file declares. An attribute of an
// unknown type is allocated at its declared size before it is read (a 325-byte file asked for
// 1.8 GB), and a known fixed-size type is read at its own size whatever the file declares, so the
// next "attribute" starts inside the value and may claim anything. Under ASan one such file took
// 116 s. Found by fuzz/reader_fuzzer.cpp; the inputs are fuzz/corpus/reader/found_*.exr. The
// core's lenient mode lets some of them through (an empty type name, a duplicate attribute), the
// strict one refuses them all; files written by OpenEXR pass it.
// The check is ExrCoreFile's opening (strict headers, chunk tables against the file size): the deep
// reader and inspect open files through ExrCoreFile itself; readers built on OpenEXR's C++ library
// (read_flat_exr) call this first.
#pragma once

#include <string>

namespace multirig {

/// ExrCoreFile's Error, "<path>: cannot read the header: <the core library's first complaint>
/// (damaged file?)", when a header is invalid; bytes of the file in the message are escaped
/// (printable, \xNN). Reads the headers only.
void check_exr_headers(const std::string& path);

}  // namespace multirig
