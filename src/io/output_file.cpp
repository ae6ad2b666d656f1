#include "multirig/io/output_file.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <system_error>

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

// The temporary names of `final` are ".<stem>.tmp-<host>-<pid>-<n><ext>" beside it.
std::string temp_prefix(const fs::path& final) {
    std::string prefix(1, '.');
    return prefix.append(final.stem().string()).append(".tmp-");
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
        const std::string fields = name.substr(prefix.size());  // "<pid>-<n><ext>"
        char* end_pid = nullptr;
        const long pid = std::strtol(fields.c_str(), &end_pid, 10);
        if (pid <= 0 || *end_pid != '-' || pid == ::getpid()) continue;
        if (::kill(pid_t(pid), 0) != 0 && errno == ESRCH) {
            std::error_code rm;
            fs::remove(it->path(), rm);
        }
    }
}
}  // namespace

OutputFile::OutputFile(fs::path final_path) : final_(std::move(final_path)) {
    if (final_.empty()) throw Error("", "empty output file name");
    fs::path folder = final_.parent_path();
    std::error_code ec;
    if (!folder.empty()) make_output_folder(folder);
    if (fs::is_directory(final_, ec)) throw Error(final_.string(), "is a folder");
    static const std::string host = host_name();
    remove_stale_temps(final_, host);
    static std::atomic<unsigned> counter{0};
    std::string name = temp_prefix(final_);
    name.append(host).append("-").append(std::to_string(::getpid())).append("-");
    name.append(std::to_string(counter++)).append(final_.extension().string());
    temp_ = folder / name;
}

OutputFile::~OutputFile() {
    if (!committed_) {
        std::error_code ec;
        fs::remove(temp_, ec);
    }
}

void OutputFile::commit() {
    std::error_code ec;
    fs::rename(temp_, final_, ec);
    if (ec) throw Error(final_.string(), "cannot rename the finished output into place: " + ec.message());
    committed_ = true;
}

void write_text_file(const std::filesystem::path& path, const std::string& text) {
    OutputFile out(path);
    {
        std::ofstream f(out.temp_path(), std::ios::binary);
        f << text;
        f.flush();
        if (!f) throw Error(path.string(), "cannot write");
    }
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
        throw Error(where, "'" + printable(name) + "' holds a control character");
    if (extensions.size() == 0) return;
    std::string ext = fs::path(name).extension().string();
    for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    std::string list;
    for (const char* e : extensions) {
        if (ext == e) return;
        list += (list.empty() ? "" : " or ") + std::string(e);
    }
    throw Error(where, "'" + printable(name) + "' must end in " + list);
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
