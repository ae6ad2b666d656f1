// An OpenEXR file opened for reading through OpenEXR's core C API (openexr.h, libOpenEXRCore):
// the one place that opens an exr_context_t, and the one translation of its errors.
//
// Contract:
// - Opening checks, in this order, and throws Error(path, one-line reason): the file exists and
//   is a regular file, starts with the OpenEXR magic number, its headers parse (the core library
//   validates every attribute against the file size), and every part's chunk offset table (8
//   bytes a chunk, stored in the file) fits in the file. That last check runs before the library
//   allocates the table (it does so on the first chunk request), so a header that claims billions
//   of chunks is refused in microseconds, and the table never takes more memory than the file's
//   size.
// - header(i) is part i's header converted to OpenEXR's C++ Imf::Header (every attribute, unknown
//   types as Imf::OpaqueAttribute), for callers that pass attributes on to a writer or ask for the
//   standard ones. A part without a `type` attribute gets the one its storage implies (as
//   Imf::MultiPartInputFile does).
// - The library's messages never reach stderr: they are kept (per thread) and become the reason
//   of the Error that check() throws.
// Thread safety: after construction, context(), header() and check() may be used from any number
// of threads at once (the core API reads chunks with pread and is safe for concurrent readers).
#pragma once

#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/openexr.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace multirig {

class ExrCoreFile {
  public:
    explicit ExrCoreFile(const std::string& path);
    ~ExrCoreFile();
    ExrCoreFile(const ExrCoreFile&) = delete;
    ExrCoreFile& operator=(const ExrCoreFile&) = delete;

    const std::string& path() const { return path_; }
    exr_const_context_t context() const { return ctx_; }
    int parts() const { return int(headers_.size()); }
    const Imf::Header& header(int part) const { return headers_.at(size_t(part)); }
    exr_storage_t storage(int part) const { return storage_.at(size_t(part)); }
    uint64_t file_size() const { return file_size_; }

    /// Throws Error(path, doing + ": " + the library's last message on this thread, or the code's
    /// name) unless rv is EXR_ERR_SUCCESS.
    void check(exr_result_t rv, const std::string& doing) const;

  private:
    Imf::Header convert_header(int part) const;

    std::string path_;
    exr_context_t ctx_ = nullptr;
    uint64_t file_size_ = 0;
    std::vector<Imf::Header> headers_;
    std::vector<exr_storage_t> storage_;
};

/// The initializer of every core context multirig opens (reading or writing): the library's
/// messages are kept for core_check instead of printed, buffers come from std::malloc/std::free.
exr_context_initializer_t core_context_initializer();

/// Throws Error(path, doing + ": " + the library's first message on this thread since the last
/// call (or the code's name) + suffix) unless rv is EXR_ERR_SUCCESS; clears the kept message
/// either way.
void core_check(exr_result_t rv, const std::string& path, const std::string& doing,
                const char* suffix = "");

/// True for EXR_STORAGE_DEEP_SCANLINE and EXR_STORAGE_DEEP_TILED.
inline bool is_deep_storage(exr_storage_t s) {
    return s == EXR_STORAGE_DEEP_SCANLINE || s == EXR_STORAGE_DEEP_TILED;
}

}  // namespace multirig
