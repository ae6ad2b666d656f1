// Outputs are written under a temporary name in the target folder and renamed on success, so that
// a failed or interrupted run never leaves a partial file under the final name.
//
// The temporary name is `.<stem>.tmp-<host>-<pid>-<n><ext>` in the same folder (same file
// system, so the rename is atomic on POSIX), keeping the extension. A process killed outright
// (SIGKILL, out of memory) leaves its temporary files; the next OutputFile of the same final name
// removes those of this host whose pid is gone (a live process's, or another host's writing to a
// shared folder, are left alone). A missing target folder is made by the
// constructor (as a Write node with "create directories" does), the same for every command; one
// that cannot be made is an Error naming it, raised before any work is done.
//
// The rules on output names every command obeys (docs/shot-file.md, "Outputs"): check_output_name
// and check_distinct_files below. An output replaces the file at its name (a rerun replaces the
// previous run's outputs); it never replaces an input of the same command, nor another output.
// Not thread-safe; one OutputFile per output.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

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

/// Whether a file name holds a control character (a byte below 0x20, or DEL): every command refuses
/// such a name, input or output, since a NUL would cut it short where the file is opened.
bool holds_control_character(std::string_view name);

/// An output name is not empty, holds no control character (NUL included: a name cut short would
/// be written elsewhere) and, when `extensions` are given, ends in one of them (case-insensitive,
/// e.g. {".exr"}): Error(where, ...) otherwise.
void check_output_name(const std::string& name, std::initializer_list<const char*> extensions,
                       const std::string& where);

/// A file name and where it was given ("shot.json: output.left", "-o").
struct NamedFile {
    std::string where;
    std::string path;
    std::string shown;  ///< the name as messages show it (its frame pattern); path when empty
};

/// What a name resolves to: the absolute path with symlinks, "." and ".." resolved as far as it
/// exists (std::filesystem::weakly_canonical), so that two names of one file compare equal.
std::string file_identity(const std::string& path);

/// Error(later output's where, ...) when two of `outputs` are one file (file_identity, or one
/// inode: hard links), or one of them is one of `inputs`: an output would silently replace the
/// other, or what it is made of.
void check_distinct_files(const std::vector<NamedFile>& outputs,
                          const std::vector<NamedFile>& inputs);

}  // namespace multirig
