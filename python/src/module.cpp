// multirig._multirig: the extension module behind `import multirig` (design.md 10).
#include <signal.h>

#include "bindings.h"
#include "multirig/io/output_file.h"

namespace {
// SIGTERM (a farm's scancel) and SIGHUP (a closed terminal) end Python by default, which would
// leave the temporaries of a composite, render or flatten running without the GIL. Where they
// still have their default action, they keep it, the temporaries removed first. SIGINT is
// Python's (KeyboardInterrupt at the job's next block, which removes them as it unwinds); a
// handler the program installs replaces this one.
void remove_temporaries_on_termination() {
    for (const int signal : {SIGTERM, SIGHUP}) {
        struct sigaction old {};
        if (sigaction(signal, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;
        struct sigaction sa {};
        sa.sa_handler = multirig::remove_temporaries_and_die;
        sigemptyset(&sa.sa_mask);
        sigaction(signal, &sa, nullptr);
    }
}
}  // namespace

PYBIND11_MODULE(_multirig, m) {
    using namespace multirig::python;
    // Docstrings are written once, as the .pyi stub holds them (a test compares the two); the
    // signatures live in the stub, not in a generated first line.
    py::options options;
    options.disable_function_signatures();
    m.doc() = "multirig: seamless stereo compositing of deep OpenEXR images from several rigs.";
    m.attr("__version__") = MULTIRIG_VERSION;
    bind_errors(m);
    bind_deep(m);
    bind_shot(m);
    bind_composite(m);
    bind_threads(m);
    bind_render(m);
    bind_gil_probe(m);
    remove_temporaries_on_termination();
}
