// Outputs are written under a temporary name in the target folder and renamed on success, so that
// a failed or interrupted run never leaves a partial file under the final name.
//
// The temporary name is `.<stem>.tmp-<host>-<pid>-<random><ext>` in the same folder (same file
// system, so the rename is atomic on POSIX), keeping the extension. It is created exclusively
// (O_CREAT|O_EXCL|O_NOFOLLOW: create_exclusive below) and written through the descriptor that
// created it, never reopened by name: a file, symlink or FIFO someone planted at the name is
// never opened, followed, truncated or blocked on, and the random part (64 bits) makes the name
// unpredictable. The final rename replaces whatever is at the final name: a symlink there is
// replaced itself, its target is never written.
//
// A process killed outright (SIGKILL, out of memory) leaves its temporary files; the next
// OutputFile of the same final name removes those of this host whose pid is gone (regular files
// of this user only; a live process's, or another host's writing to a shared folder, are left
// alone). A process stopped by a signal removes them itself: every live OutputFile's temporary
// name is kept in a fixed table that remove_temporaries_now() unlinks from a signal handler.
// A missing target folder is made by the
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
    /// The temporary file, open for reading and writing (owned: closed by commit() or the
    /// destructor; read back to patch a header, exr_header_patch.h). Write through it, never by
    /// temp_path(): the name could be replaced under us, the file cannot.
    int fd() const { return fd_; }
    /// Closes the file and renames temp -> final (replacing an existing final file, or a symlink
    /// there itself). Error on failure.
    void commit();
    bool committed() const { return committed_; }

private:
  void close_file();
  std::filesystem::path final_;
  std::filesystem::path temp_;
  int fd_ = -1;
  int slot_ = -1;  // in the table remove_temporaries_now() unlinks
  bool committed_ = false;
};

/// Creates `path` as a new, empty regular file open for reading and writing (mode 0666 less the
/// umask): O_RDWR|O_CREAT|O_EXCL|O_NOFOLLOW|O_CLOEXEC, so that anything already at `path` (a file,
/// a symlink even dangling, a FIFO) is refused with EEXIST, never opened or followed. Returns the
/// descriptor, or -1 with errno set.
int create_exclusive(const std::filesystem::path& path);

/// Unlinks the temporary file of every OutputFile of this process not yet committed or destroyed.
/// Async-signal-safe (atomics and unlink on a fixed table, no allocation): a signal handler that
/// ends the process calls it first, so that no temporary is left behind.
void remove_temporaries_now() noexcept;

/// A signal handler for a signal that should end the process: remove_temporaries_now(), then the
/// signal's default action (the process ends by the signal, as if no handler were installed).
extern "C" void remove_temporaries_and_die(int signal);

/// Writes all of `bytes` to `fd` (retrying short writes and EINTR); false with errno on failure.
bool write_all(int fd, const void* bytes, size_t size);

/// Writes a whole text file (JSON, SVG, README) under a temporary name and renames it into place.
void write_text_file(const std::filesystem::path& path, const std::string& text);

/// Makes `dir` and its parents as needed (as a Write node with "create directories" does);
/// Error(where, or dir when empty, "cannot create the output folder...") when it cannot.
void make_output_folder(const std::filesystem::path& dir, const std::string& where = "");

/// Whether a file name holds a control character (a byte below 0x20, or DEL): every command refuses
/// such a name, input or output, since a NUL would cut it short where the file is opened.
bool holds_control_character(std::string_view name);

/// An output name is not empty, holds no control character (NUL included: a name cut short would
/// be written elsewhere), and, when `extensions` are given, ends in one
/// of them (case-insensitive, e.g. {".exr"}): Error(where, ...) otherwise.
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
