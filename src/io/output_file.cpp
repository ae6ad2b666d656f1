#include "multirig/io/output_file.h"

#include <fstream>

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <system_error>

#include "multirig/base/error.h"

namespace fs = std::filesystem;

namespace multirig {

OutputFile::OutputFile(fs::path final_path) : final_(std::move(final_path)) {
    if (final_.empty()) throw Error("", "empty output file name");
    fs::path folder = final_.parent_path();
    std::error_code ec;
    if (!folder.empty()) make_output_folder(folder);
    if (fs::is_directory(final_, ec)) throw Error(final_.string(), "is a folder");
    static std::atomic<unsigned> counter{0};
    std::string name(1, '.');
    name.append(final_.stem().string());
    name.append(".tmp-").append(std::to_string(::getpid())).append("-");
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

void check_output_name(const std::string& name, std::initializer_list<const char*> extensions,
                       const std::string& where) {
    if (name.empty()) throw Error(where, "must not be empty");
    for (const char c : name)
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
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
            if (ids[k] == ids[i])
                throw Error(w, shown(outputs[i]) + " is the same file as " +
                                   seen_from(outputs[k].where, w) + " (" + shown(outputs[k]) +
                                   "): one output would replace the other");
        for (const NamedFile& in : inputs)
            if (file_identity(in.path) == ids[i])
                throw Error(w, shown(outputs[i]) + " is the input " + seen_from(in.where, w) +
                                   ": an output never replaces an input");
    }
}

}  // namespace multirig
