// Every file a shot names, frame by frame: the outputs' planned names, the inputs and outputs as
// check_distinct_files compares them, and the checks across a run of frames (docs/shot-file.md's
// output rules). Names only: nothing here opens a file or needs the compositor.
#pragma once

#include <array>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "multirig/io/output_file.h"
#include "multirig/pipeline/shot.h"

namespace multirig {

/// The final names of one frame's outputs ("" = not written).
struct OutputPlan {
    std::array<std::string, 2> flat, deep;  ///< [eye_index]; deep beside flat: <name>.deep.exr
    std::string stereo;                     ///< one multi-view EXR
    std::string preview;                    ///< prefix of <prefix>.sbs.png, <prefix>.anaglyph.png
    /// Every file, in the order FrameResult::written lists them: left (and its deep), right
    /// (and its deep), stereo, side-by-side, anaglyph.
    std::vector<std::string> files() const;
    /// The JSON path of the key that names each of files() ("output.left (its deep file)").
    std::vector<std::string> keys() const;
};

/// The names of the shot's outputs at `frame` (frame patterns expanded), or the patterns
/// themselves without one.
OutputPlan plan_outputs(const Shot& shot, std::optional<int> frame);

/// Every file a shot reads at `frame` (the shot file, each pass of each rig) and writes (the
/// plan's files), each named by its JSON path ("shot.json: rigs[0].left", "shot.json:
/// output.right"), for check_distinct_files (io/output_file.h).
struct ShotFiles {
    std::vector<NamedFile> inputs, outputs;
};
ShotFiles shot_files(const Shot& shot, int frame);

/// Across the frames of a run (each frame's own files are checked by check_distinct_files):
/// Error when one frame's output is another frame's input or output, or when an output has no
/// frame pattern and there is more than one frame (each frame would replace the one before).
/// Names are compared as written (absolute, lexically normal), not through the file system.
void check_frame_range_files(const Shot& shot, const std::vector<int>& frames);

/// A file written once for a run of frames (composite's --stats): Error(file.where, ...) when it
/// is one frame's input or output, by name as check_frame_range_files compares them.
void check_range_side_file(const Shot& shot, const std::vector<int>& frames, const NamedFile& file);

/// A file a command writes beside the frames (analyze's SVG): Error(where, ...) unless its name
/// obeys check_output_name with one of `extensions` and it is none of the shot's inputs at
/// `frame` (the shot file itself, every pass of every rig).
void check_side_output(const Shot& shot, int frame, const std::string& path,
                       std::initializer_list<const char*> extensions, const std::string& where);

}  // namespace multirig
