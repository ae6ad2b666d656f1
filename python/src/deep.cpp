// read_deep, DeepImage (numpy views of the library's DeepRows), flatten, read_flat.
#include <cmath>
#include <cstring>
#include <memory>

#include "bindings.h"
#include "deep_image.h"
#include "multirig/base/error.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/deep/flatten.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/flat_exr_reader.h"

namespace multirig::python {

namespace {

std::shared_ptr<DeepImage> read_deep(py::object path_obj, py::object view_obj, py::object part_obj,
                                     py::object max_memory) {
    auto img = std::make_shared<DeepImage>();
    img->path = path_arg(path_obj, "read_deep: path");
    ReadOptions o;
    o.view = str_arg(view_obj, "read_deep: view", "");
    o.part = str_arg(part_obj, "read_deep: part", "");
    o.max_memory = bytes_arg(max_memory, "read_deep: max_memory");
    o.require_z_alpha = false;  // any deep file may be read; flatten asks for Z and A
    {
        WithoutGil release;
        DeepExrReader reader(img->path, o);
        img->rows = reader.read_all(&img->report);
        img->display_window = reader.display_window();
        img->view = reader.view();
        img->warnings = reader.warnings();
        img->count_samples();
    }
    if (img->report.any_fix()) img->warnings.push_back(img->path + ": " + img->report.to_string());
    warn_all(img->warnings);
    return img;
}

// ---- DeepImage.from_arrays ---------------------------------------------------------------------

template <typename T>
bool has_dtype(const py::array& a) {
    return py::isinstance<py::array_t<T>>(a);
}

// A C-contiguous copy-free view when the array already is one (otherwise numpy copies it).
template <typename T>
py::array_t<T, py::array::c_style> contiguous(const py::array& a) {
    return py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
}

std::vector<uint64_t> offsets_from_counts(py::handle h, const std::string& where, Bounds& region,
                                          int x0, int y0) {
    if (!py::isinstance<py::array>(h))
        throw Error(where, "must be a numpy.ndarray (H x W, uint32), not " + type_name(h));
    py::array a = py::reinterpret_borrow<py::array>(h);
    if (a.ndim() != 2)
        throw Error(where, "must have 2 dimensions (H x W), not " + std::to_string(a.ndim()));
    if (!has_dtype<uint32_t>(a))
        throw Error(where, "dtype " + py::str(a.dtype()).cast<std::string>() + ", expected uint32");
    const auto H = a.shape(0), W = a.shape(1);
    if (H > (1 << 20) || W > (1 << 20) || x0 > (1 << 30) - W || y0 > (1 << 30) - H)
        throw Error(where, "image too large or origin too far");
    region = {x0, y0, x0 + int(W), y0 + int(H)};
    auto c = contiguous<uint32_t>(a);
    std::vector<uint64_t> offsets(region.area() + 1, 0);
    for (size_t p = 0; p < region.area(); ++p) offsets[p + 1] = offsets[p] + c.data()[p];
    return offsets;
}

DeepChannel channel_from_array(const std::string& name, py::handle h, size_t samples,
                               const std::string& where) {
    if (!py::isinstance<py::array>(h))
        throw Error(where, "must be a numpy.ndarray (one value per sample), not " + type_name(h));
    py::array a = py::reinterpret_borrow<py::array>(h);
    if (a.ndim() != 1 || size_t(a.shape(0)) != samples)
        throw Error(where, "must have shape (" + std::to_string(samples) +
                               ",), one value per sample (the sum of counts)");
    DeepChannel ch{{name, SampleType::Float}, {}, {}};
    if (has_dtype<float>(a)) {
        auto c = contiguous<float>(a);
        ch.values.assign(c.data(), c.data() + samples);
    } else if (has_dtype<uint32_t>(a)) {
        ch.spec.type = SampleType::Uint;
        auto c = contiguous<uint32_t>(a);
        ch.ids.assign(c.data(), c.data() + samples);
    } else if (py::str(a.dtype()).cast<std::string>() == "float16") {
        ch.spec.type = SampleType::Half;  // widened to float in memory, as the reader does
        auto c = contiguous<float>(a);
        ch.values.assign(c.data(), c.data() + samples);
    } else {
        throw Error(where, "dtype " + py::str(a.dtype()).cast<std::string>() +
                               ", expected float32, float16 or uint32 (ids)");
    }
    if (ch.is_uint() && (name == "Z" || name == "ZBack" || name == "A"))
        throw Error(where, "must be float32 or float16 (it is a depth or alpha channel)");
    return ch;
}

// The invariants the reader establishes (exr_reader.h); arrays that break them are refused, not
// silently fixed: the caller made them.
void check_depth_and_alpha(const DeepRows& rows, const std::string& where) {
    const int z = rows.z_channel(), zb = rows.zback_channel(), a = rows.alpha_channel();
    for (int c : {z, zb, a}) {
        if (c < 0) continue;
        const auto& v = rows.channels[size_t(c)].values;
        for (size_t s = 0; s < v.size(); ++s)
            if (!std::isfinite(v[s]))
                throw Error(where + "['" + rows.channels[size_t(c)].spec.name + "']",
                            "sample " + std::to_string(s) + " is not finite");
    }
    if (z >= 0 && zb >= 0)
        for (size_t s = 0; s < rows.total_samples(); ++s)
            if (rows.channels[size_t(zb)].values[s] < rows.channels[size_t(z)].values[s])
                throw Error(where + "['ZBack']", "sample " + std::to_string(s) + " is before Z");
}

int tuple_int(py::handle t, size_t i, const std::string& where) {
    return int_arg(py::reinterpret_borrow<py::tuple>(t)[i], where, -(1 << 30), 1 << 30);
}

py::tuple int_tuple(py::handle h, size_t n, const std::string& where) {
    if (!(py::isinstance<py::tuple>(h) || py::isinstance<py::list>(h)) || py::len(h) != n)
        throw Error(where, "must be a tuple of " + std::to_string(n) + " ints, not " +
                               type_name(h));
    return py::tuple(py::reinterpret_borrow<py::object>(h));
}

std::shared_ptr<DeepImage> from_arrays(py::object counts, py::object channels, py::object origin,
                                       py::object display_window) {
    const std::string where = "DeepImage.from_arrays";
    auto img = std::make_shared<DeepImage>();
    const py::tuple o = int_tuple(origin, 2, where + ": origin");
    img->rows.offsets = offsets_from_counts(counts, where + ": counts", img->rows.region,
                                            tuple_int(o, 0, where + ": origin[0]"),
                                            tuple_int(o, 1, where + ": origin[1]"));
    if (!py::isinstance<py::dict>(channels))
        throw Error(where + ": channels", "must be a dict {name: ndarray}, not " +
                                              type_name(channels));
    for (auto [key, value] : py::reinterpret_borrow<py::dict>(channels)) {
        if (!py::isinstance<py::str>(key) || key.cast<std::string>().empty())
            throw Error(where + ": channels", "names must be non-empty str");
        const std::string name = key.cast<std::string>();
        img->rows.channels.push_back(channel_from_array(
            name, value, img->rows.total_samples(), where + ": channels['" + name + "']"));
    }
    check_depth_and_alpha(img->rows, where + ": channels");
    if (display_window.is_none()) {
        img->display_window = img->rows.region;
    } else {
        const py::tuple d = int_tuple(display_window, 4, where + ": display_window");
        img->display_window = {tuple_int(d, 0, where + ": display_window[0]"),
                               tuple_int(d, 1, where + ": display_window[1]"),
                               tuple_int(d, 2, where + ": display_window[2]"),
                               tuple_int(d, 3, where + ": display_window[3]")};
        if (img->display_window.empty())
            throw Error(where + ": display_window", "must be (x0, y0, x1, y1) with x0 < x1, y0 < y1");
    }
    WithoutGil release;
    if (img->rows.z_channel() >= 0) sort_samples(img->rows, 1);
    img->count_samples();
    return img;
}

// ---- flatten -----------------------------------------------------------------------------------

std::vector<std::shared_ptr<DeepImage>> image_list(py::handle h, const std::string& where) {
    std::vector<std::shared_ptr<DeepImage>> out;
    if (py::isinstance<DeepImage>(h)) {
        out.push_back(h.cast<std::shared_ptr<DeepImage>>());
    } else if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
        size_t i = 0;
        for (py::handle item : h) {
            if (!py::isinstance<DeepImage>(item))
                throw Error(where + "[" + std::to_string(i) + "]",
                            "must be a DeepImage (read_deep), not " + type_name(item));
            out.push_back(item.cast<std::shared_ptr<DeepImage>>());
            ++i;
        }
    } else {
        throw Error(where, "must be a DeepImage or a list of them (render passes), not " +
                               type_name(h));
    }
    if (out.empty()) throw Error(where, "give at least one DeepImage");
    for (size_t k = 1; k < out.size(); ++k)
        if (out[k]->display_window != out[0]->display_window)
            throw Error(where + "[" + std::to_string(k) + "]",
                        "display window " + out[k]->display_window.to_string() + " differs from " +
                            "images[0]'s " + out[0]->display_window.to_string());
    return out;
}

std::vector<const DeepRows*> rows_of(const std::vector<std::shared_ptr<DeepImage>>& images) {
    std::vector<const DeepRows*> ptrs;
    for (const auto& i : images) ptrs.push_back(&i->rows);
    return ptrs;
}

py::array flatten(py::object images_obj, py::object threads_obj) {
    const auto images = image_list(images_obj, "flatten: images");
    const int threads = int_arg(threads_obj, "flatten: threads", 0, 1 << 16);
    FlatImage flat;
    FlattenStats stats;
    try {
        WithoutGil release;
        flat = flatten_passes(rows_of(images), images[0]->display_window, &stats, threads);
    } catch (const Error& e) {
        // The merge names passes by index ("pass 1"); the user knows them by file name.
        const std::string& w = e.where();
        if (w.rfind("pass ", 0) != 0) throw;
        const size_t k = std::stoul(w.substr(5));
        if (k >= images.size()) throw;
        throw Error(images[k]->path.empty() ? "flatten: images[" + std::to_string(k) + "]"
                                            : images[k]->path,
                    e.problem());
    }
    if (stats.dropped_uint) warn_all({"uint channels (ids) are not part of flat output; dropped"});
    return pixel_array(flat);
}

py::list flat_channels(py::object images_obj) {
    const auto images = image_list(images_obj, "flat_channels: images");
    // The channel union of the merge, from the channel lists alone (no samples copied).
    std::vector<DeepRows> shells(images.size());
    for (size_t k = 0; k < images.size(); ++k)
        for (const auto& spec : images[k]->rows.specs())
            shells[k].channels.push_back(DeepChannel{spec, {}, {}});
    std::vector<const DeepRows*> ptrs;
    for (const auto& s : shells) ptrs.push_back(&s);
    py::list names;
    for (const auto& spec : flat_channel_specs(concatenate_passes(ptrs, 1))) names.append(spec.name);
    return names;
}

py::dict read_flat(py::object path_obj, py::object view_obj) {
    const std::string path = path_arg(path_obj, "read_flat: path");
    const std::string view = str_arg(view_obj, "read_flat: view", "");
    FlatImage flat;
    {
        WithoutGil release;
        flat = read_flat_exr(path, view);
    }
    py::dict d;
    d["pixels"] = pixel_array(flat);
    d["channels"] = channel_names(flat);
    py::list types;
    for (const auto& c : flat.channels) types.append(to_string(c.spec.type));
    d["channel_types"] = types;
    d["data_window"] = bounds_tuple(flat.data_window);
    d["display_window"] = bounds_tuple(flat.display_window);
    return d;
}

}  // namespace

void DeepImage::count_samples() {
    counts.resize(rows.region.area());
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = uint32_t(rows.offsets[p + 1] - rows.offsets[p]);
}

py::array pixel_array(const FlatImage& flat) {
    const size_t H = size_t(flat.data_window.height()), W = size_t(flat.data_window.width());
    const size_t C = flat.channels.size();
    py::array_t<float> out({py::ssize_t(H), py::ssize_t(W), py::ssize_t(C)});
    float* dst = out.mutable_data();
    {
        WithoutGil release;
        for (size_t c = 0; c < C; ++c) {
            const float* src = flat.channels[c].values.data();
            for (size_t p = 0; p < H * W; ++p) dst[p * C + c] = src[p];
        }
    }
    return out;
}

py::list channel_names(const FlatImage& flat) {
    py::list names;
    for (const auto& c : flat.channels) names.append(c.spec.name);
    return names;
}

void bind_deep(py::module_& m) {
    py::class_<DeepImage, std::shared_ptr<DeepImage>> cls(m, "DeepImage", DeepImage::doc);
    bind_deep_image_views(cls);
    cls.def_static("from_arrays", &from_arrays, py::arg("counts"), py::arg("channels"),
                   py::arg("origin") = py::make_tuple(0, 0), py::arg("display_window") = py::none(),
                   DeepImage::from_arrays_doc);
    m.def("read_deep", &read_deep, py::arg("path"), py::arg("view") = py::none(), py::kw_only(),
          py::arg("part") = py::none(), py::arg("max_memory") = "4G", DeepImage::read_deep_doc);
    m.def("flatten", &flatten, py::arg("images"), py::kw_only(), py::arg("threads") = 0,
          R"(Merges deep images (render passes of one camera) and flattens them.

Front-to-back "over" of each pixel's tidy samples (OpenEXR's merge, then the deep sample rules),
exactly as `multirig flatten`. Returns a float32 ndarray H x W x C over the union of the images'
data windows (row 0 is its top row); the channels are flat_channels(images): the colour channels,
then A, then Z (front depth of the first sample with non-zero alpha, inf where there is none).
Half channels are computed in float; the CLI writes them as half. Releases the GIL.

images: a DeepImage or a list of them with the same display window.
threads: 0 = the CPUs this process may use.)");
    m.def("flat_channels", &flat_channels, py::arg("images"),
          R"(The channel names flatten(images) returns, in its order (colour channels, A, Z).)");
    m.def("read_flat", &read_flat, py::arg("path"), py::arg("view") = py::none(),
          R"(Reads a flat EXR (a composite's output) whole, as float.

Returns {"pixels": float32 ndarray H x W x C over the data window, "channels": [names],
"channel_types": ["half" | "float", ...], "data_window": (x0, y0, x1, y1), "display_window":
(x0, y0, x1, y1)} (half-open bounds).
view: the part whose view attribute it is (a multi-view file), None for the first part.)");
}

}  // namespace multirig::python
