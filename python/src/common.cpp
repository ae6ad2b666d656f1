// Errors, argument conversion and JSON <-> Python for every binding file (bindings.h).
#include <cmath>
#include <filesystem>
#include <limits>
#include <new>

#include "bindings.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/base/json.h"

namespace multirig::python {

namespace {

// Owned by the module for the life of the process (a module's exception types are never freed).
PyObject* error_type = nullptr;
PyObject* warning_type = nullptr;

void raise_error(const std::string& message, const std::string& where,
                 const std::string& problem) {
    py::object exc = py::reinterpret_borrow<py::object>(error_type)(message);
    exc.attr("where") = where;
    exc.attr("problem") = problem;
    PyErr_SetObject(error_type, exc.ptr());
}

// The value of an int or a numpy integer (PyNumber_Index); `overflow` when not a long long.
long long index_value(py::handle h, bool& overflow) {
    auto i = py::reinterpret_steal<py::object>(PyNumber_Index(h.ptr()));
    if (!i) throw py::error_already_set();
    int of = 0;
    const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &of);
    overflow = of != 0;
    return v;
}

// A str as UTF-8; one that has none (a lone surrogate, '\ud800') is an Error at `where`, not
// pybind11's RuntimeError "Unable to cast".
std::string utf8_of(py::handle h, const std::string& where) {
    Py_ssize_t size = 0;
    const char* text = PyUnicode_AsUTF8AndSize(h.ptr(), &size);
    if (!text) {
        PyErr_Clear();
        throw Error(where, "holds a character that has no UTF-8 form (a lone surrogate)");
    }
    return std::string(text, size_t(size));
}

// A number: an int, a float or a numpy scalar, not an array (np.array([0.2]) has __index__ and
// __float__, which raise TypeError or warn): arrays have a length.
bool is_scalar_number(py::handle h) {
    return !py::hasattr(h, "__len__") && (PyLong_Check(h.ptr()) || PyFloat_Check(h.ptr()) ||
                                          PyIndex_Check(h.ptr()) || py::hasattr(h, "__float__"));
}

// A list that holds itself, or JSON nested deeper than any config, must not overflow the stack.
constexpr int kMaxJsonDepth = 64;

nlohmann::json to_json_at(py::handle h, const std::string& where, int depth) {
    if (depth > kMaxJsonDepth)
        throw Error(where, "nested more than " + std::to_string(kMaxJsonDepth) + " levels deep");
    if (h.is_none()) return nullptr;
    if (PyBool_Check(h.ptr())) return h.ptr() == Py_True;
    if (py::isinstance<py::str>(h)) return utf8_of(h, where);
    if (is_scalar_number(h)) {
        if (PyLong_Check(h.ptr()) || (!PyFloat_Check(h.ptr()) && PyIndex_Check(h.ptr()))) {
            bool overflow = false;
            const long long v = index_value(h, overflow);
            if (overflow) throw Error(where, "integer out of range");
            return v;
        }
        const double v = PyFloat_AsDouble(h.ptr());
        if (v == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            throw Error(where, "a " + type_name(h) + " is not a number JSON can hold");
        }
        // JSON has no NaN or infinity; the config readers would say "must be finite" anyway.
        if (!std::isfinite(v)) throw Error(where, "must be finite (JSON has no NaN or infinity)");
        return v;
    }
    if (py::isinstance<py::dict>(h)) {
        nlohmann::json j = nlohmann::json::object();
        for (auto [key, value] : py::reinterpret_borrow<py::dict>(h)) {
            if (!py::isinstance<py::str>(key))
                throw Error(where, "key " + py::repr(key).cast<std::string>() +
                                       " is not a str (JSON keys are strings)");
            const std::string k = utf8_of(key, where);
            j[k] = to_json_at(value, json_path(where, k), depth + 1);
        }
        return j;
    }
    if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
        nlohmann::json j = nlohmann::json::array();
        size_t i = 0;
        for (py::handle item : h) {
            j.push_back(to_json_at(item, where + "[" + std::to_string(i) + "]", depth + 1));
            ++i;
        }
        return j;
    }
    throw Error(where, "a " + type_name(h) + " is not JSON (dict, list, str, number, bool, None)");
}

}  // namespace

void bind_errors(py::module_& m) {
    error_type = PyErr_NewExceptionWithDoc(
        "multirig.Error",
        "Bad input (a file, a shot value, an argument): a ValueError whose message is the CLI's\n"
        "one line without 'multirig: ', e.g. 'shot.json: rigs[1].interaxial: must be > 0'.\n"
        "Attributes: where (the file name or JSON path, may be empty), problem (what is wrong).",
        PyExc_ValueError, nullptr);
    warning_type = PyErr_NewExceptionWithDoc(
        "multirig.MultirigWarning",
        "What the CLI prints as 'multirig: warning: ...' (inconsistent blends allowed, samples\n"
        "the reader fixed, id channels dropped from flat output).",
        PyExc_UserWarning, nullptr);
    m.add_object("Error", py::handle(error_type));
    m.add_object("MultirigWarning", py::handle(warning_type));
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const Error& e) {
            raise_error(e.what(), e.where(), e.problem());
        } catch (const std::bad_alloc&) {
            throw;  // pybind11's MemoryError
        } catch (const py::builtin_exception&) {
            throw;  // pybind11's own (its translator maps them)
        } catch (const std::filesystem::filesystem_error& e) {
            // As the CLI: "<file>: <problem>" (a symlink loop), not the library's words.
            const std::string where = printable(e.path1().string());
            raise_error(where + ": " + e.code().message(), where, e.code().message());
        } catch (const std::exception& e) {
            // What the CLI would print after "multirig: " (e.g. an OpenEXR or JSON library message).
            raise_error(e.what(), "", e.what());
        }
    });
}

std::string type_name(py::handle h) {
    return py::str(py::type::handle_of(h).attr("__qualname__")).cast<std::string>();
}

std::string path_arg(py::handle h, const std::string& where) {
    if (py::isinstance<py::str>(h)) return utf8_of(h, where);
    if (py::hasattr(h, "__fspath__")) {
        py::object p = py::module_::import("os").attr("fspath")(h);
        if (py::isinstance<py::str>(p)) return utf8_of(p, where);
    }
    throw Error(where, "must be a file name (str or os.PathLike), not " + type_name(h));
}

std::string str_arg(py::handle h, const std::string& where, std::optional<std::string> fallback) {
    if (h.is_none() && fallback) return *fallback;
    if (py::isinstance<py::str>(h)) return utf8_of(h, where);
    throw Error(where, "must be a str" + std::string(fallback ? " or None" : "") + ", not " +
                           type_name(h));
}

int int_arg(py::handle h, const std::string& where, int lo, int hi) {
    if (PyBool_Check(h.ptr()) || PyFloat_Check(h.ptr()) || !PyIndex_Check(h.ptr()))
        throw Error(where, "must be an int, not " + type_name(h));
    bool overflow = false;
    const long long v = index_value(h, overflow);
    if (overflow || v < lo || v > hi)
        throw Error(where, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return int(v);
}

bool bool_arg(py::handle h, const std::string& where) {
    if (!PyBool_Check(h.ptr())) throw Error(where, "must be a bool, not " + type_name(h));
    return h.ptr() == Py_True;
}

size_t bytes_arg(py::handle h, const std::string& where) {
    if (py::isinstance<py::str>(h)) return parse_byte_size(h.cast<std::string>(), where);
    if (PyBool_Check(h.ptr()) || PyFloat_Check(h.ptr()) || !PyIndex_Check(h.ptr()))
        throw Error(where, "must be a size in bytes (int) or a str such as '4G', not " +
                               type_name(h));
    bool overflow = false;
    const long long v = index_value(h, overflow);
    if (overflow || v < 1) throw Error(where, "must be at least 1 byte");
    return size_t(v);
}

py::object callable_arg(py::handle h, const std::string& where) {
    if (h.is_none() || PyCallable_Check(h.ptr())) return py::reinterpret_borrow<py::object>(h);
    throw Error(where, "must be callable or None, not " + type_name(h));
}

nlohmann::json to_json(py::handle h, const std::string& where) { return to_json_at(h, where, 0); }

py::object from_json(const nlohmann::json& j) {
    switch (j.type()) {
        case nlohmann::json::value_t::null: return py::none();
        case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
        case nlohmann::json::value_t::number_integer: return py::int_(j.get<int64_t>());
        case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<uint64_t>());
        case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
        case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
        case nlohmann::json::value_t::array: {
            py::list l;
            for (const auto& v : j) l.append(from_json(v));
            return l;
        }
        case nlohmann::json::value_t::object: {
            py::dict d;
            for (const auto& [k, v] : j.items()) d[py::str(k)] = from_json(v);
            return d;
        }
        default: return py::none();  // binary and discarded values never come out of the library
    }
}

py::tuple bounds_tuple(const Bounds& b) { return py::make_tuple(b.x0, b.y0, b.x1, b.y1); }

void warn_all(const std::vector<std::string>& lines) {
    for (const auto& w : lines)
        if (PyErr_WarnEx(warning_type, w.c_str(), 1) < 0) throw py::error_already_set();
}

void check_signals() {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() < 0) throw py::error_already_set();
}

}  // namespace multirig::python
