// The shot report (`multirig report`, design.md 10): one static HTML page for a stereo supervisor,
// readable without a server, a network or any JSON:
//
//   - a summary: frames done / missing / failed, compute time, hosts, tool version;
//   - the camera, the rig table (interaxial, convergence, HIT) and the blend table with analyze's
//     verdicts (disparity-consistent, monotone parallax, C1 at the interval ends);
//   - the parallax plot (analyze's SVG);
//   - a timing plot over frames (inline SVG);
//   - per frame: status, thumbnails of the anaglyph and side-by-side previews (linked to the
//     full-size files), time, the paper's statistics (rays opaque before the blend, blends that
//     contributed nothing, intersection tests and deep pixels crossed per ray) and warnings.
//
// Files, all in the report folder: index.html, parallax.svg, thumbs/<frame>.anaglyph.png and
// thumbs/<frame>.sbs.png (made from the frame's previews when the shot writes previews; kept
// when newer than their preview). Everything is written under temporary names and renamed.
#pragma once

#include <filesystem>

#include "multirig/app/farm_status.h"

namespace multirig {

/// Writes the report of `status` (its frames, in order) for `shot` (which must have a camera)
/// into `dir` (made as needed). Returns the path of index.html.
std::filesystem::path write_shot_report(const Shot& shot, const ShotStatus& status,
                                        const std::filesystem::path& dir);

}  // namespace multirig
