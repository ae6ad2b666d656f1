#include "multirig/base/regular_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "multirig/base/error.h"

namespace multirig {

namespace {
// Closes a descriptor on every way out.
struct Fd {
    int fd;
    ~Fd() { ::close(fd); }
};

std::string mib(uintmax_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g MiB", double(bytes) / (1 << 20));
    return buf;
}

uintmax_t file_size(int fd) {
    struct stat st {};
    return ::fstat(fd, &st) == 0 ? uintmax_t(st.st_size) : 0;
}

// `size` bytes from `offset`, or fewer where the file ends (it may shrink while read).
std::string read_at(int fd, const std::string& path, uintmax_t offset, uintmax_t size) {
    std::string text(size_t(size), '\0');
    size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::pread(fd, &text[done], text.size() - done, off_t(offset + done));
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw Error(path, std::string("cannot read: ") + std::strerror(errno));
        if (n == 0) break;
        done += size_t(n);
    }
    text.resize(done);
    return text;
}
}  // namespace

int open_regular_file(const std::string& path) {
    if (path.empty()) throw Error("", "a file name is empty");
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
        const int e = errno;
        if (e == ENOENT) throw Error(path, "cannot open file");  // the words of every reader
        throw Error(path, std::string("cannot open file: ") + std::strerror(e));
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        throw Error(path,
                    S_ISDIR(st.st_mode) ? "is a folder, not a regular file" : "not a regular file");
    }
    return fd;
}

std::string read_regular_file(const std::string& path, uintmax_t max_bytes,
                              const std::string& what) {
    const Fd f{open_regular_file(path)};
    const uintmax_t size = file_size(f.fd);
    const auto too_large = [&] {
        return Error(path, "larger than " + mib(max_bytes) + ", the most " + what + " may be");
    };
    if (size > max_bytes) throw too_large();
    // One byte past the size: a file growing while read is still held to the cap.
    std::string text = read_at(f.fd, path, 0, size + 1);
    if (text.size() > max_bytes) throw too_large();
    return text;
}

std::string read_regular_file_tail(const std::string& path, uintmax_t max_bytes) {
    const Fd f{open_regular_file(path)};
    const uintmax_t size = file_size(f.fd);
    const uintmax_t from = size > max_bytes ? size - max_bytes : 0;
    return read_at(f.fd, path, from, size - from);
}

}  // namespace multirig
