// WithoutGil and its test probe (bindings.h).
#include <chrono>
#include <condition_variable>
#include <mutex>

#include "bindings.h"

namespace multirig::python {

namespace {

struct GilProbe {
    std::mutex mutex;
    std::condition_variable ticked;
    uint64_t ticks = 0;
    bool armed = false;
    double timeout_s = 0;
    int stretches = 0, without_tick = 0;
};

GilProbe& probe() {
    static GilProbe p;
    return p;
}

uint64_t probe_ticks() {
    std::lock_guard lock(probe().mutex);
    return probe().ticks;
}

// The end of a stretch: with the probe armed, wait for a tick newer than `since`.
void await_tick(uint64_t since) {
    GilProbe& p = probe();
    std::unique_lock lock(p.mutex);
    if (!p.armed) return;
    const auto timeout = std::chrono::duration<double>(p.timeout_s);
    const bool seen = p.ticked.wait_for(lock, timeout, [&] { return p.ticks > since; });
    ++p.stretches;
    if (!seen) ++p.without_tick;
}

}  // namespace

WithoutGil::WithoutGil() : ticks_at_start_(probe_ticks()) {}
WithoutGil::~WithoutGil() { await_tick(ticks_at_start_); }

void bind_gil_probe(py::module_& m) {
    m.def("_gil_probe_arm", [](double timeout_s) {
        std::lock_guard lock(probe().mutex);
        GilProbe& p = probe();
        p.armed = true;
        p.timeout_s = timeout_s;
        p.stretches = p.without_tick = 0;
    });
    m.def("_gil_probe_tick", [] {
        {
            std::lock_guard lock(probe().mutex);
            ++probe().ticks;
        }
        probe().ticked.notify_all();
    });
    m.def("_gil_probe_result", [] {
        std::lock_guard lock(probe().mutex);
        probe().armed = false;
        return py::make_tuple(probe().stretches, probe().without_tick);
    });
    m.def("_gil_probe_hold", [] { await_tick(probe_ticks()); });
}

}  // namespace multirig::python
