#include "multirig/base/parallel_rows.h"

#include <ImfThreading.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <memory>
#include <mutex>

namespace multirig {
namespace {
int g_threads = 0;
std::unique_ptr<tbb::global_control> g_control;
std::mutex g_mutex;
}  // namespace

void set_global_threads(int threads) {
    std::lock_guard lock(g_mutex);
    g_threads = threads > 0 ? threads : tbb::info::default_concurrency();
    g_control = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      size_t(g_threads));
    Imf::setGlobalThreadCount(g_threads);
}

int global_threads() {
    std::lock_guard lock(g_mutex);
    return g_threads > 0 ? g_threads : tbb::info::default_concurrency();
}

void parallel_rows(int y0, int y1, int threads, const std::function<void(int y)>& fn) {
    if (y1 <= y0) return;
    if (threads == 1 || y1 - y0 == 1) {
        for (int y = y0; y < y1; ++y) fn(y);
        return;
    }
    auto body = [&] {
        tbb::parallel_for(tbb::blocked_range<int>(y0, y1), [&](const tbb::blocked_range<int>& r) {
            for (int y = r.begin(); y < r.end(); ++y) fn(y);
        });
    };
    if (threads > 1) {
        tbb::task_arena arena(threads);
        arena.execute(body);
    } else {
        body();
    }
}

}  // namespace multirig
