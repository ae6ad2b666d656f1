// The stereo QC of a shot's frames (docs/qc.md): what `multirig qc` prints and Python's
// multirig.qc() returns. Each frame's figures come from its stamp when the stamp is current
// (frame_stamp.h: written by composite, of the outputs as written), else from a composite that
// writes nothing (FrameSession::measure_qc). Either way they are the figures of the output with
// its floating window.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/shot.h"
#include "multirig/pipeline/stereo_qc.h"

namespace multirig {

struct FrameQcEntry {
    int frame = 0;
    bool from_stamp = false;  ///< the stamp's figures (else composited now)
    FrameQc qc;
    std::vector<std::string> warnings;  ///< of the composite (none from a stamp)
};

struct ShotQc {
    QcLimits limits;
    std::vector<FrameQcEntry> frames;

    bool within_limits() const;
    /// {"limits", "within_limits", "frames_outside": [frame...], "parallax_pct": {"min", "max"}
    /// over the shot, "frames": [{"frame", "from": "stamp"|"composite", "qc": FrameQc}]}.
    nlohmann::json to_json() const;
};

/// The QC of `frames` of `shot` (complete: it has its camera). `starting(frame, index, count)`,
/// when set, hears each frame before its figures are found. Throws the frame job's errors.
ShotQc shot_qc(const Shot& shot, const std::vector<int>& frames, const FrameJobOptions& options,
               const std::function<void(int, size_t, size_t)>& starting = {});

}  // namespace multirig
