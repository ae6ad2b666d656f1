// `multirig demo --frames A-B`: the castle move (pipeline/camera_move.h) in one folder, made with
// the library only: its renders, its keyed shot composited frame by frame (flat EXRs and
// previews per frame, stamps), the stereo QC depth chart over the frames, the chart of the keyed
// blend and rigs (analyze --frames), and each frame's error against its curved-ray truth.
//
// Layout of DIR (the still demo's folder): DIR/move/
//   castle-move.shot.json, <rig>.<eye>.####.exr     the move (render --scene castle --frames)
//   out/move.<eye>.####.exr, out/move.####.sbs.png, out/move.####.anaglyph.png    per frame
//   castle-move.shot.stamps/                        the frames' stamps (a rerun skips done ones)
//   qc-depth.svg        the QC depth chart over the frames (docs/qc.md, "The chart")
//   frames.svg          the blend interval and the parallax at its ends over the frames
//   truth.txt           per frame: the dolly, the blend, the error against the truth per eye
//   README.txt
// The truth of a frame is render_curved of the moved scene with the frame's rigs and blend,
// compared with the frame composited without its floating window (the truth has no masks);
// truth_every > 1 measures every n-th frame of the run (and its last), as it costs more than the
// composite.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "multirig/base/cancel.h"
#include "multirig/io/display_transform.h"
#include "multirig/render/curved_truth.h"

namespace multirig {

struct MoveDemoOptions {
    std::string dir = "multirig-demo";  ///< the move goes into dir/move
    std::vector<int> frames;
    int width = 1024, height = 429;
    int spp = 8;
    uint64_t seed = 0;
    int threads = 0;
    int truth_every = 1;
    std::shared_ptr<const DisplayTransform> display;
    std::function<void(const std::string&)> log;
    const CancelFlag* cancel = nullptr;
};

struct MoveFrameError {
    int frame = 0;
    double dolly = 0, start = 0, end = 0;
    ImageError error[2];
};

struct MoveDemoResult {
    std::string shot;  ///< DIR/move/castle-move.shot.json
    std::vector<MoveFrameError> errors;
    bool within_limits = false;  ///< every frame within the shot's QC limits
    double seconds = 0;
};

MoveDemoResult run_move_demo(const MoveDemoOptions& options);

/// truth.txt's table.
std::string move_errors_text(const std::vector<MoveFrameError>& errors);

}  // namespace multirig
