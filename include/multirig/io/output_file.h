// Outputs are written under a temporary name in the target folder and renamed on success, so that
// a failed or interrupted run never leaves a partial file under the final name.
//
// The temporary name is `.<stem>.tmp-<pid>-<n><ext>` in the same folder (same file system, so
// the rename is atomic on POSIX), keeping the extension. A missing target folder is an Error
// naming the folder, raised by the constructor (before any work is done).
// Not thread-safe; one OutputFile per output.
#pragma once

#include <filesystem>
#include <string>

namespace multirig {

class OutputFile {
public:
    explicit OutputFile(std::filesystem::path final_path);
    ~OutputFile();  ///< removes the temporary file unless commit() succeeded
    OutputFile(const OutputFile&) = delete;
    OutputFile& operator=(const OutputFile&) = delete;

    const std::filesystem::path& temp_path() const { return temp_; }
    const std::filesystem::path& final_path() const { return final_; }
    /// Renames temp -> final (replacing an existing final file). Error on failure.
    void commit();
    bool committed() const { return committed_; }

private:
    std::filesystem::path final_;
    std::filesystem::path temp_;
    bool committed_ = false;
};

/// Writes a whole text file (JSON, SVG, README) under a temporary name and renames it into place.
void write_text_file(const std::filesystem::path& path, const std::string& text);

/// Makes `dir` and its parents as needed (as a Write node with "create directories" does);
/// Error(where, or dir when empty, "cannot create the output folder...") when it cannot.
void make_output_folder(const std::filesystem::path& dir, const std::string& where = "");

}  // namespace multirig
