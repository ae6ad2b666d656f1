#include "multirig/io/output_file.h"

#include <fstream>

#include <unistd.h>

#include <atomic>
#include <system_error>

#include "multirig/base/error.h"

namespace fs = std::filesystem;

namespace multirig {

OutputFile::OutputFile(fs::path final_path) : final_(std::move(final_path)) {
    if (final_.empty()) throw Error("", "empty output file name");
    fs::path folder = final_.parent_path();
    std::error_code ec;
    if (!folder.empty() && !fs::is_directory(folder, ec))
        throw Error(folder.string(), "output folder does not exist");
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

}  // namespace multirig
