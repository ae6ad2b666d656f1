// DeepImage: a whole deep image held by the library's DeepRows, shown to Python as numpy views.
//
// The views share the DeepRows' memory (no copy) and are read-only: the samples are sorted by
// (Z, ZBack) and flatten relies on it; to change samples, copy the arrays and build a new image
// with DeepImage.from_arrays. The per-pixel counts are the one array the library does not hold
// (it keeps offsets); they are computed once when the image is made and viewed like the rest.
#pragma once

#include "bindings.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/deep/flat_image.h"
#include "multirig/io/exr_reader.h"

namespace multirig::python {

struct DeepImage {
    DeepRows rows;                 ///< region = the data window, half-open
    std::vector<uint32_t> counts;  ///< samples per pixel, row-major over rows.region
    Bounds display_window;
    std::string path, view;        ///< "" for images made from arrays / files without views
    ReadReport report;             ///< what the reader fixed (exr_reader.h)
    std::vector<std::string> warnings;

    /// Fills counts from rows.offsets.
    void count_samples();

    static const char* doc;
    static const char* from_arrays_doc;
    static const char* read_deep_doc;
};

/// The properties and views of DeepImage (deep_image.cpp).
void bind_deep_image_views(py::class_<DeepImage, std::shared_ptr<DeepImage>>& cls);

/// A float32 ndarray H x W x C of a flat image's data window (a copy: the library holds planes).
py::array pixel_array(const FlatImage& flat);
py::list channel_names(const FlatImage& flat);

}  // namespace multirig::python
