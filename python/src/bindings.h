// The Python module `multirig._multirig` (re-exported by the package `multirig`): the shared
// helpers of the binding files.
//
// The binding layer is thin: each Python function converts its arguments, releases the GIL,
// calls the library, and converts the result. Arguments that come from users are taken as
// py::object and converted here, so that a wrong type is a multirig.Error naming the argument
// ("read_deep: path: must be ...") rather than pybind11's multi-line TypeError.
//
// Errors: multirig::Error (and any other std::exception the library lets out, as the CLI does)
// becomes multirig.Error, a ValueError whose str() is the CLI's message without "multirig: ",
// with attributes `where` and `problem` (error.h); std::bad_alloc stays MemoryError.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "multirig/base/bounds.h"

namespace multirig::python {

namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_deep(py::module_& m);
void bind_shot(py::module_& m);
void bind_composite(py::module_& m);
void bind_threads(py::module_& m);
void bind_render(py::module_& m);

// ---- arguments (each throws Error(where, problem) on a wrong type or value) ------------------

/// The Python type's name, for messages ("int", "numpy.ndarray").
std::string type_name(py::handle h);
/// A file name: str or os.PathLike (pathlib.Path).
std::string path_arg(py::handle h, const std::string& where);
/// A str; None gives `fallback` when it is set (else an Error).
std::string str_arg(py::handle h, const std::string& where,
                    std::optional<std::string> fallback = std::nullopt);
/// An int (not bool; numpy integers accepted) in [lo, hi].
int int_arg(py::handle h, const std::string& where, int lo, int hi);
/// True or False (not 0 or 1: a flag given a number is a mistake).
bool bool_arg(py::handle h, const std::string& where);
/// A byte size: an int, or a str as the CLI's --max-memory ("4G", "512M").
size_t bytes_arg(py::handle h, const std::string& where);
/// A callable or None.
py::object callable_arg(py::handle h, const std::string& where);

// ---- JSON <-> Python --------------------------------------------------------------------------

/// dict/list/tuple/str/int/float/bool/None (and numpy scalars) -> JSON. `where` is the JSON path
/// of `h` for messages ("<dict>:", "shot: rigs[0]"); nesting is capped (a list holding itself is
/// an Error, not a stack overflow).
nlohmann::json to_json(py::handle h, const std::string& where);
py::object from_json(const nlohmann::json& j);

// ---- arrays -----------------------------------------------------------------------------------

/// A read-only numpy view of `n` values at `data` (shape/strides in elements), kept alive by
/// `owner` (no copy).
template <typename T>
py::array readonly_view(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
    py::array a;
    if (data == nullptr)  // an empty std::vector: numpy needs a real (empty) buffer
        a = py::array_t<T>(shape);
    else
        a = py::array_t<T>(shape, data, owner);
    a.attr("setflags")(py::arg("write") = false);
    return a;
}

/// (x0, y0, x1, y1), half-open.
py::tuple bounds_tuple(const Bounds& b);

/// Issues each line as a Python warning (category multirig.MultirigWarning, a UserWarning). Needs the GIL.
void warn_all(const std::vector<std::string>& lines);

/// Raises KeyboardInterrupt (as py::error_already_set) when the user pressed Ctrl-C; called from
/// long-running library callbacks (takes the GIL for the check).
void check_signals();

// ---- the GIL ----------------------------------------------------------------------------------

/// Releases the GIL for one stretch of library work: every binding's long call holds one of
/// these around its work. For the tests it carries a probe (bind_gil_probe): while armed, the end
/// of each such stretch waits, up to the probe's timeout, until another Python thread has called
/// `_gil_probe_tick()` since the stretch began. Only a thread that could take the GIL can call
/// it, so a stretch that saw a tick proves the GIL was free inside it, whatever the machine's
/// speed: the test needs no clock (a stretch that kept the GIL sees none, and times out).
class WithoutGil {
  public:
    WithoutGil();
    ~WithoutGil();
    WithoutGil(const WithoutGil&) = delete;
    WithoutGil& operator=(const WithoutGil&) = delete;

  private:
    uint64_t ticks_at_start_;
    py::gil_scoped_release release_;  // last: the GIL is released after the count is read
};

/// multirig._multirig._gil_probe_arm(timeout_s), _gil_probe_tick(), _gil_probe_result() ->
/// (stretches, stretches_without_a_tick) and _gil_probe_hold() (a stretch that keeps the GIL:
/// the probe's own negative control).
void bind_gil_probe(py::module_& m);

}  // namespace multirig::python
