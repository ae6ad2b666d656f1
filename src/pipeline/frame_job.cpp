#include "multirig/pipeline/frame_job.h"

#include "multirig/pipeline/frame_session.h"
#include "multirig/pipeline/frame_stamp.h"

namespace multirig {

FrameResult run_frame(const Shot& shot, int frame, const FrameJobOptions& job) {
    // The stamp's key is taken before the frame runs: an input changed meanwhile makes it stale.
    const nlohmann::json stamp_key =
        job.stamp ? frame_stamp_key(shot, frame, job) : nlohmann::json();
    FrameSession session(shot, frame, job, SessionRows::Stream);
    FrameResult r = session.write();
    // Finish: the stamp, after every output is in place.
    if (job.stamp) write_frame_stamp(shot, r, stamp_key);
    return r;
}

FrameImages composite_frame(const Shot& shot, int frame, const FrameJobOptions& job) {
    FrameSession session(shot, frame, job, SessionRows::Stream);
    return session.images(session.shot().blends);  // the frame's, its keys evaluated
}

}  // namespace multirig
