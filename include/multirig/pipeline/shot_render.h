// `multirig render --shot SHOT.json`: the deep renders a shot composites, rendered from a
// procedural scene at the shot's camera, each rig inside its clipping planes from the shot's
// blends (design.md 2, clip_planes_of_blends), to the file names the shot gives its inputs. A
// keyed shot (shot_keys.h) renders each frame with that frame's rigs and blends.
#pragma once

#include <vector>

#include "multirig/pipeline/shot.h"
#include "multirig/render/render_job.h"
#include "multirig/stereo/rig_config.h"

namespace multirig {

/// One frame's renders.
struct ShotRenders {
    int frame = 0;
    RigSet rigs;  ///< the shot's camera and the frame's rigs, with the frame's clipping planes
    std::vector<DeepRenderTarget> targets;  ///< rig by rig, left before right
};

/// The files to render for `frames` (frame patterns expanded), frame by frame: per rig one file
/// per eye, or its multi-view file ("views") with both eyes. Errors (nothing made yet): the shot
/// has no camera ("<file>: camera"), an eye with several passes ("<file>: rigs[k].left"), a file
/// named twice (two rigs' or eyes' names, or a name without a frame pattern over several
/// frames), a frame's keyed values (shot_values_at).
std::vector<ShotRenders> shot_render_targets(const Shot& shot, const std::vector<int>& frames);

}  // namespace multirig
