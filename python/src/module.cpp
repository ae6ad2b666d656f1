// multirig._multirig: the extension module behind `import multirig` (DESIGN.md 10).
#include "bindings.h"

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
}
