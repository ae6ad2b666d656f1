// DeepImage's properties: numpy views of its DeepRows (deep_image.h).
#include "deep_image.h"

#include "multirig/base/error.h"

namespace multirig::python {

const char* DeepImage::doc = R"(A deep image: per-pixel sample lists, as numpy views without a copy.

Pixel (x, y) of the data window (half-open (x0, y0, x1, y1), absolute EXR pixel coordinates) owns
samples offsets[p] .. offsets[p + 1] - 1 of every channel, p = (y - y0) * width + (x - x0);
counts[y - y0, x - x0] is their number. Samples are sorted by (Z, ZBack) in each pixel; colour is
premultiplied by A. Half channels are held (and viewed) as float32; channel_types says "half".
Every array is read-only and keeps the image alive.)";

const char* DeepImage::read_deep_doc = R"(Reads a whole deep OpenEXR file (scanline or tiled, any part or view).

view: "left", "right", ... for a multi-view file (None: the file's default view).
part: a part name (None: the first deep part of the view).
max_memory: cap on what the read may allocate, bytes or a str as the CLI's ("4G", "512M").
The reader's fixes (NaN depths dropped, alpha clamped, unsorted pixels sorted) are counted in
DeepImage.report and issued as MultirigWarning. Releases the GIL while reading.
Raises multirig.Error with the CLI's message for a missing, damaged or non-deep file.)";

const char* DeepImage::from_arrays_doc = R"(Makes a deep image from numpy arrays (copied).

counts: uint32 ndarray H x W, samples per pixel.
channels: {name: ndarray of shape (counts.sum(),)}, in channel order: float32 (a float channel),
    float16 (a half channel, held as float) or uint32 (ids). Z, ZBack and A must be finite and
    ZBack >= Z; flatten needs Z and A.
origin: (x0, y0) of the data window; display_window: (x0, y0, x1, y1), default the data window.
Samples are stably sorted by (Z, ZBack) in each pixel.
Raises multirig.Error naming the argument for a wrong type, dtype or shape.)";

namespace {

py::dict report_dict(const ReadReport& r) {
    py::dict d;
    d["pixels_sorted"] = r.pixels_sorted;
    d["nan_z_dropped"] = r.nan_z_dropped;
    d["alpha_clamped"] = r.alpha_clamped;
    d["zback_fixed"] = r.zback_fixed;
    d["samples_read"] = r.samples_read;
    return d;
}

py::array samples_view(py::object self, const std::string& name) {
    const DeepImage& img = self.cast<const DeepImage&>();
    const int c = img.rows.find(name);
    if (c < 0) {
        std::string list;
        for (const auto& ch : img.rows.channels) list += (list.empty() ? "" : ", ") + ch.spec.name;
        throw Error(img.path.empty() ? "DeepImage" : img.path,
                    "no channel '" + name + "' (channels: " + list + ")");
    }
    const DeepChannel& ch = img.rows.channels[size_t(c)];
    const auto n = py::ssize_t(img.rows.total_samples());
    if (ch.is_uint()) return readonly_view(ch.ids.data(), {n}, self);
    return readonly_view(ch.values.data(), {n}, self);
}

}  // namespace

void bind_deep_image_views(py::class_<DeepImage, std::shared_ptr<DeepImage>>& cls) {
    cls.def_property_readonly(
        "counts",
        [](py::object self) {
            const DeepImage& img = self.cast<const DeepImage&>();
            return readonly_view(img.counts.data(),
                                 {img.rows.region.height(), img.rows.region.width()}, self);
        },
        "uint32 ndarray H x W: samples per pixel of the data window.");
    cls.def_property_readonly(
        "offsets",
        [](py::object self) {
            const DeepImage& img = self.cast<const DeepImage&>();
            return readonly_view(img.rows.offsets.data(), {py::ssize_t(img.rows.offsets.size())},
                                 self);
        },
        "uint64 ndarray of H * W + 1 entries: pixel p's samples are offsets[p] .. offsets[p+1]-1.");
    cls.def("samples", &samples_view, py::arg("name"),
            "The channel's samples, one per sample: float32 (half and float channels) or uint32.");
    cls.def("__getitem__", &samples_view, py::arg("name"), "Same as samples(name).");
    cls.def(
        "__contains__",
        [](const DeepImage& img, const std::string& name) { return img.rows.find(name) >= 0; },
        py::arg("name"), "True when the image has the channel.");
    cls.def_property_readonly(
        "channels",
        [](const DeepImage& img) {
            py::list l;
            for (const auto& c : img.rows.channels) l.append(c.spec.name);
            return l;
        },
        "Channel names, in the file's order.");
    cls.def_property_readonly(
        "channel_types",
        [](const DeepImage& img) {
            py::dict d;
            for (const auto& c : img.rows.channels) d[py::str(c.spec.name)] = to_string(c.spec.type);
            return d;
        },
        "{name: 'half' | 'float' | 'uint'}: each channel's type in the file.");
    cls.def_property_readonly(
        "data_window", [](const DeepImage& img) { return bounds_tuple(img.rows.region); },
        "(x0, y0, x1, y1), half-open: the pixels the arrays cover.");
    cls.def_property_readonly(
        "display_window", [](const DeepImage& img) { return bounds_tuple(img.display_window); },
        "(x0, y0, x1, y1), half-open: the image's frame.");
    cls.def_property_readonly(
        "shape",
        [](const DeepImage& img) {
            return py::make_tuple(img.rows.region.height(), img.rows.region.width());
        },
        "(H, W) of the data window.");
    cls.def_property_readonly(
        "total_samples", [](const DeepImage& img) { return img.rows.total_samples(); },
        "Samples in the image.");
    cls.def_readonly("path", &DeepImage::path, "The file read ('' for an image made from arrays).");
    cls.def_readonly("view", &DeepImage::view, "The view read ('' when the file has no views).");
    cls.def_property_readonly(
        "report", [](const DeepImage& img) { return report_dict(img.report); },
        "What the reader fixed: pixels_sorted, nan_z_dropped, alpha_clamped, zback_fixed, "
        "samples_read.");
    cls.def_readonly("warnings", &DeepImage::warnings, "The reader's warnings (also issued).");
    cls.def("__repr__", [](const DeepImage& img) {
        return "<multirig.DeepImage " + (img.path.empty() ? std::string("(arrays)") : img.path) +
               (img.view.empty() ? "" : " view " + img.view) + " " + img.rows.region.to_string() +
               ", " + std::to_string(img.rows.total_samples()) + " samples>";
    });
}

}  // namespace multirig::python
