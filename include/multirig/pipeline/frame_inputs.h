// The renders of one frame: the read and tidy stages of the frame job (design.md 5, 3.4).
//
// Opening checks every pass of every rig eye against the shot's camera (design.md 2: the same
// resolution, framing, focal length and square pixels) before anything is written. Reading is
// block by block: rows [y0, y1) of every rig eye, its passes merged (merge_passes) or, for one
// pass, made tidy where it is not (OpenEXR's rules, so that overlapping or coincident samples are
// handled alike), and radial depth made planar (design.md 2) when the shot says so. The samples
// of a block are capped (max_memory) on the count tables, before any sample is read.
//
// Thread safety: a FrameInputs is used by one frame job at a time; read_block runs every rig
// eye on its own task (each owns its readers).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "multirig/deep/deep_rows.h"
#include "multirig/io/exr_reader.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot.h"

namespace multirig {

/// Refuses a render whose display window (it must start at (0, 0)), pixel aspect ratio or
/// multirig:focal_px differ from `camera`'s, naming the file and both values.
void check_render_camera(const DeepExrReader& reader, const Camera& camera);

/// Rows of every rig eye: rows[k][eye_index(e)].
struct RigRows {
    std::vector<std::array<DeepRows, 2>> rows;
    /// The same, as the compositor takes them (pointers into `rows`).
    std::vector<std::array<const DeepRows*, 2>> pointers() const;
};

class FrameInputs {
public:
    /// Opens every pass of every rig eye of `shot` at `frame`, resolves the frame's camera and
    /// rigs from the first passes' headers (frame_rigs.h) and checks every pass against that
    /// camera; `threads` (resolved) decode each reader's chunks. Error names the file or the
    /// JSON path.
    FrameInputs(const Shot& shot, int frame, size_t max_memory, int threads);

    /// The frame's camera and rigs, resolved when the inputs were opened.
    const FrameRigs& frame_rigs() const { return rigs_; }

    /// The readers' warnings, in input order (rig, eye, pass).
    const std::vector<std::string>& warnings() const { return warnings_; }
    /// The header the outputs of eye `eye` (eye_index) pass on: rig 0's first pass of that eye.
    const Imf::Header& header(int eye) const;
    /// Every rig eye's channels (the union over its passes), without rows or samples: enough
    /// for the compositor's output channel lists.
    RigRows channel_lists() const;

    /// Reads rows [y0, y1) of every rig eye (see the banner): sorted, tidy, planar depth, each
    /// covering [0, W) x [y0, y1). Read reports are added to `report` in input order. Error
    /// (naming the first input) when the block's samples need more than max_memory.
    RigRows read_block(int y0, int y1, int threads, ReadReport& report);

private:
    struct EyeSource {
        std::vector<std::unique_ptr<DeepExrReader>> passes;
    };
    void check_block_memory(Bounds region);
    DeepRows read_eye(EyeSource& source, Bounds region, ReadReport& report) const;

    std::vector<std::array<EyeSource, 2>> sources_;  // [rig][eye_index]
    FrameRigs rigs_;
    Camera camera_;
    DepthKind depth_;
    size_t max_memory_;
    std::vector<std::string> warnings_;
};

}  // namespace multirig
