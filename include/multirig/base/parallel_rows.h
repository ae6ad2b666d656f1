// The one row-parallel helper: every per-row loop in multirig goes through it.
//
// Rows are independent (a cast ray never leaves its slice), so work is split on y with oneTBB.
// threads == 1 runs inline on the calling thread (for debugging); threads <= 0 means all cores.
// Results must never depend on the thread count: fn(y) may only write state owned by row y.
#pragma once

#include <functional>

namespace multirig {

void parallel_rows(int y0, int y1, int threads, const std::function<void(int y)>& fn);

/// Sets the process-wide thread count (oneTBB's arena and OpenEXR's decompression pool).
/// threads <= 0: all cores.
void set_global_threads(int threads);
int global_threads();

}  // namespace multirig
