#include "multirig/io/exr_header_patch.h"

#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <set>
#include <vector>

#include "multirig/base/error.h"

namespace multirig {

namespace {

static_assert(std::endian::native == std::endian::little, "OpenEXR files are little-endian");

constexpr uint32_t kMagic = 20000630;
constexpr uint32_t kMultipartFlag = 0x1000;
constexpr size_t kReadStep = 64 * 1024;
constexpr size_t kMaxHeaders = size_t(64) << 20;  // bytes of headers read at most

// The file's first bytes, read as the parse needs them.
class Prefix {
  public:
    Prefix(int fd, const std::string& path) : fd_(fd), path_(path) {}
    // Byte `at` (reading more as needed); Error at the end of the file.
    const uint8_t* need(size_t at, size_t count) {
        while (bytes_.size() < at + count) {
            if (bytes_.size() >= kMaxHeaders) throw Error(path_, "headers larger than 64 MiB");
            const size_t old = bytes_.size();
            bytes_.resize(old + kReadStep);
            const ssize_t n = pread(fd_, bytes_.data() + old, kReadStep, off_t(old));
            if (n < 0) throw Error(path_, std::string("cannot read: ") + std::strerror(errno));
            bytes_.resize(old + size_t(n));
            if (n == 0) throw Error(path_, "damaged header (the file ends inside it)");
        }
        return bytes_.data() + at;
    }
    // The null-terminated string at `at`, `at` moved past it.
    std::string text(size_t& at) {
        std::string s;
        for (;;) {
            const char c = char(*need(at++, 1));
            if (c == '\0') return s;
            if (s.size() > 255) throw Error(path_, "damaged header (a name over 255 bytes)");
            s += c;
        }
    }

  private:
    int fd_;
    const std::string& path_;
    std::vector<uint8_t> bytes_;
};

}  // namespace

void patch_exr_doubles(int fd, const std::string& path,
                       const std::map<std::string, double>& numbers) {
    Prefix file(fd, path);
    uint32_t magic = 0, version = 0;
    std::memcpy(&magic, file.need(0, 4), 4);
    std::memcpy(&version, file.need(4, 4), 4);
    if (magic != kMagic) throw Error(path, "not an OpenEXR file");
    const bool multipart = (version & kMultipartFlag) != 0;
    std::set<std::string> patched;
    size_t at = 8;
    for (;;) {                              // each header: attributes until an empty name
        if (*file.need(at, 1) == 0) break;  // multi-part: the empty header ends the list
        for (;;) {
            const std::string name = file.text(at);
            if (name.empty()) break;
            const std::string type = file.text(at);
            int32_t size = 0;
            std::memcpy(&size, file.need(at, 4), 4);
            at += 4;
            if (size < 0) throw Error(path, "damaged header (attribute " + name + ")");
            const auto it = numbers.find(name);
            if (it != numbers.end() && type == "double" && size == 8) {
                if (pwrite(fd, &it->second, 8, off_t(at)) != 8)
                    throw Error(path, std::string("cannot write: ") + std::strerror(errno));
                patched.insert(name);
            }
            at += size_t(size);
        }
        if (!multipart) break;
    }
    for (const auto& [name, value] : numbers)
        if (!patched.count(name))
            throw Error(path, "no double attribute " + name + " in its header to set");
}

}  // namespace multirig
