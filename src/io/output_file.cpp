#include "multirig/io/output_file.h"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <system_error>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"

namespace fs = std::filesystem;

namespace multirig {

namespace {
std::string host_name() {
    char name[256] = {};
    if (gethostname(name, sizeof name - 1) != 0) return "host";
    std::string s(name);
    for (char& c : s)
        if (c == '-' || c == '/') c = '_';  // the name's fields are split at '-'
    return s;
}

// The temporary names of `final` are ".<stem>.tmp-<host>-<pid>-<random><ext>" beside it.
std::string temp_prefix(const fs::path& final) {
    std::string prefix(1, '.');
    return prefix.append(final.stem().string()).append(".tmp-");
}

// 64 random bits as 16 hex digits: the part of a temporary name no one can predict.
std::string random_part() {
    uint64_t r = 0;
    if (getrandom(&r, sizeof r, 0) != ssize_t(sizeof r)) {
        std::random_device device;  // getrandom missing (old kernel): the same source, by name
        r = (uint64_t(device()) << 32) ^ device();
    }
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(r));
    return text;
}

// Whether `path` is a regular file of this user: what a stale temporary is (a planted link or
// FIFO, or another user's file, is not ours to remove).
bool own_regular_file(const fs::path& path) {
    struct stat st {};
    return ::lstat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && st.st_uid == ::geteuid();
}

// Removes the temporary files of `final` left by processes of this host that are gone (killed,
// out of memory): their pid no longer exists. Others' (a live process, another farm host
// writing to a shared folder) are theirs.
void remove_stale_temps(const fs::path& final, const std::string& host) {
    const std::string prefix = temp_prefix(final) + host + "-";
    const std::string ext = final.extension().string();
    std::error_code ec;
    for (fs::directory_iterator it(final.parent_path().empty() ? "." : final.parent_path(), ec), end;
         !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.rfind(prefix, 0) != 0 || name.size() < prefix.size() + ext.size() ||
            name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
            continue;
        const std::string fields = name.substr(prefix.size());  // "<pid>-<random><ext>"
        char* end_pid = nullptr;
        const long pid = std::strtol(fields.c_str(), &end_pid, 10);
        if (pid <= 0 || *end_pid != '-' || pid == ::getpid()) continue;
        if (::kill(pid_t(pid), 0) != 0 && errno == ESRCH && own_regular_file(it->path())) {
            std::error_code rm;
            fs::remove(it->path(), rm);
        }
    }
}

// The temporary names remove_temporaries_now() unlinks: a fixed table, so that a signal handler
// reads it without locks or allocation. A slot is claimed (kClaimed) before its name is written
// and published (kLive) after, so that the handler never reads half a name. A temporary without
// a slot (all taken, or a name longer than PATH_MAX) is still removed by its OutputFile, only
// not by a signal's handler.
constexpr int kFree = 0, kClaimed = 1, kLive = 2;
constexpr int kSlots = 256;
struct TempSlot {
    std::atomic<int> state{kFree};
    pid_t owner = 0;  // a forked child inherits the table, not the parent's files
    char name[PATH_MAX];
};
static_assert(std::atomic<int>::is_always_lock_free, "a signal handler reads the slots");
TempSlot g_temps[kSlots];

int register_temp(const fs::path& temp) {
    std::error_code ec;
    const std::string name = fs::absolute(temp, ec).string();  // the handler may not know the cwd
    if (ec || name.size() >= PATH_MAX) return -1;
    for (int i = 0; i < kSlots; ++i) {
        int expected = kFree;
        if (!g_temps[i].state.compare_exchange_strong(expected, kClaimed)) continue;
        std::memcpy(g_temps[i].name, name.c_str(), name.size() + 1);
        g_temps[i].owner = ::getpid();
        g_temps[i].state.store(kLive, std::memory_order_release);
        return i;
    }
    return -1;
}

void unregister_temp(int slot) {
    if (slot < 0) return;
    g_temps[slot].state.store(kClaimed, std::memory_order_release);  // no longer to be unlinked
    g_temps[slot].state.store(kFree, std::memory_order_release);
}
}  // namespace

int create_exclusive(const fs::path& path) {
    int fd;
    do fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    while (fd < 0 && errno == EINTR);
    return fd;
}

void remove_temporaries_now() noexcept {
    const pid_t self = ::getpid();
    for (TempSlot& slot : g_temps)
        if (slot.state.load(std::memory_order_acquire) == kLive && slot.owner == self)
            ::unlink(slot.name);
}

extern "C" void remove_temporaries_and_die(int signal) {
    const int saved = errno;
    remove_temporaries_now();
    struct sigaction sa {};
    sa.sa_handler = SIG_DFL;
    sigemptyset(&sa.sa_mask);
    sigaction(signal, &sa, nullptr);
    ::raise(signal);  // delivered once this handler returns (the signal is blocked while it runs)
    errno = saved;
}

bool write_all(int fd, const void* bytes, size_t size) {
    const char* p = static_cast<const char*>(bytes);
    while (size > 0) {
        const ssize_t n = ::write(fd, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        p += n;
        size -= size_t(n);
    }
    return true;
}

OutputFile::OutputFile(fs::path final_path) : final_(std::move(final_path)) {
    if (final_.empty()) throw Error("", "empty output file name");
    fs::path folder = final_.parent_path();
    std::error_code ec;
    if (!folder.empty()) make_output_folder(folder);
    if (fs::is_directory(final_, ec)) throw Error(final_.string(), "is a folder");
    static const std::string host = host_name();
    remove_stale_temps(final_, host);
    const std::string fixed = temp_prefix(final_) + host + "-" + std::to_string(::getpid()) + "-";
    // The name is in the signal handler's table before the file exists, so that a signal at any
    // moment removes it (registered after, a signal between the two left it behind). A taken
    // name (64 random bits: only a planted file) is never opened: another is drawn.
    for (int attempt = 0; attempt < 16 && fd_ < 0; ++attempt) {
        temp_ = folder / (fixed + random_part() + final_.extension().string());
        slot_ = register_temp(temp_);
        fd_ = create_exclusive(temp_);
        if (fd_ >= 0) break;
        const int error = errno;
        unregister_temp(slot_);
        slot_ = -1;
        errno = error;
        if (error != EEXIST) break;
    }
    if (fd_ < 0)
        throw Error(final_.string(), "cannot create the temporary file " + temp_.string() + ": " +
                                         std::strerror(errno));
}

void OutputFile::close_file() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
}

OutputFile::~OutputFile() {
    close_file();
    if (!committed_) ::unlink(temp_.c_str());  // ours: created exclusively, a regular file
    unregister_temp(slot_);
}

void OutputFile::commit() {
    const bool closed = fd_ < 0 || ::close(fd_) == 0;  // NFS reports a failed write at close
    const int close_errno = errno;
    fd_ = -1;
    if (!closed)
        throw Error(final_.string(), std::string("cannot write: ") + std::strerror(close_errno));
    std::error_code ec;
    fs::rename(temp_, final_, ec);
    if (ec) throw Error(final_.string(), "cannot rename the finished output into place: " + ec.message());
    committed_ = true;
    unregister_temp(slot_);
    slot_ = -1;
}

void write_text_file(const std::filesystem::path& path, const std::string& text) {
    OutputFile out(path);
    if (!write_all(out.fd(), text.data(), text.size()))
        throw Error(path.string(), std::string("cannot write: ") + std::strerror(errno));
    out.commit();
}

void make_output_folder(const std::filesystem::path& dir, const std::string& where) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir))
        throw Error(where.empty() ? dir.string() : where,
                    "cannot create the output folder" + (ec ? ": " + ec.message() : std::string()));
}

bool holds_control_character(std::string_view name) {
    return std::any_of(name.begin(), name.end(), [](char c) {
        return static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
    });
}

void check_output_name(const std::string& name, std::initializer_list<const char*> extensions,
                       const std::string& where) {
    if (name.empty()) throw Error(where, "must not be empty");
    if (holds_control_character(name))
        throw Error(where, echoed(name) + " holds a control character");
    if (extensions.size() == 0) return;
    std::string ext = fs::path(name).extension().string();
    for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    std::string list;
    for (const char* e : extensions) {
        if (ext == e) return;
        list += (list.empty() ? "" : " or ") + std::string(e);
    }
    throw Error(where, echoed(name) + " must end in " + list);
}

std::string file_identity(const std::string& path) {
    std::error_code ec;
    const fs::path absolute = fs::absolute(path, ec);
    if (ec) return fs::path(path).lexically_normal().string();
    const fs::path canonical = fs::weakly_canonical(absolute, ec);
    return (ec ? absolute.lexically_normal() : canonical).string();
}

namespace {
// `other` as seen from `self`: without the file both share ("shot.json: output.left" from
// "shot.json: output.right" is "output.left").
std::string seen_from(const std::string& other, const std::string& self) {
    const size_t colon = other.find(": ");
    if (colon != std::string::npos && self.compare(0, colon + 2, other, 0, colon + 2) == 0)
        return other.substr(colon + 2);
    return other;
}

// One file by name (after symlinks, "..") or, when both exist, by device and inode (hard links).
bool same_file(const std::string& a, const std::string& b) {
    std::error_code ec;
    return a == b || fs::equivalent(a, b, ec);
}
}  // namespace

void check_distinct_files(const std::vector<NamedFile>& outputs,
                          const std::vector<NamedFile>& inputs) {
    auto shown = [](const NamedFile& f) {
        return "'" + printable(f.shown.empty() ? f.path : f.shown) + "'";
    };
    std::vector<std::string> ids;
    for (const NamedFile& f : outputs) ids.push_back(file_identity(f.path));
    for (size_t i = 0; i < outputs.size(); ++i) {
        const std::string& w = outputs[i].where;
        for (size_t k = 0; k < i; ++k)
            if (same_file(ids[k], ids[i]))
                throw Error(w, shown(outputs[i]) + " is the same file as " +
                                   seen_from(outputs[k].where, w) + " (" + shown(outputs[k]) +
                                   "): one output would replace the other");
        for (const NamedFile& in : inputs)
            if (same_file(file_identity(in.path), ids[i]))
                throw Error(w, shown(outputs[i]) + " is the input " + seen_from(in.where, w) +
                                   ": an output never replaces an input");
    }
}

}  // namespace multirig
