// set_openexr_threads: what the CLI's --threads does for the process, for a script that is the
// application.
#include <OpenEXR/ImfThreading.h>

#include "bindings.h"
#include "multirig/base/threads.h"

namespace multirig::python {

void bind_threads(py::module_& m) {
    m.def(
        "set_openexr_threads",
        [](py::object threads) {
            // The CLI does this once at its top (cli::use_threads); the library never does, and
            // nor does any other call of this module: OpenEXR's pool belongs to the application.
            const int n = resolve_threads(int_arg(threads, "set_openexr_threads: threads", 0,
                                                  1 << 16));
            Imf::setGlobalThreadCount(n);
            return n;
        },
        py::arg("threads") = 0,
        R"(Sizes OpenEXR's global thread pool (which its readers and writers use) as the CLI does.

threads: 0 = the CPUs this process may use (affinity mask, cgroup quota). Returns the count set.
The pool is process-wide state, so no other multirig call touches it: call this once at the top
of a script that is the application (a farm task, a shot tool), not inside a host application
that owns OpenEXR (Nuke, Houdini). Without it, files are compressed and decompressed on the
calling task only: the outputs are the same bytes, but a composite is slower (README, Python).)");
}

}  // namespace multirig::python
