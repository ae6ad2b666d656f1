#include "multirig/io/png_reader.h"

#include <png.h>

#include <cstring>

#include "multirig/base/error.h"

namespace multirig {

Rgba8Image read_png(const std::string& path, uint64_t max_pixels) {
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path.c_str()))
        throw Error(path, std::string("cannot read as PNG: ") + image.message);
    if (uint64_t(image.width) * image.height > max_pixels) {
        png_image_free(&image);
        throw Error(path, "PNG of " + std::to_string(image.width) + "x" +
                              std::to_string(image.height) + " pixels is larger than allowed");
    }
    image.format = PNG_FORMAT_RGBA;
    Rgba8Image out;
    out.width = int(image.width);
    out.height = int(image.height);
    out.rgba.resize(PNG_IMAGE_SIZE(image));
    if (!png_image_finish_read(&image, nullptr, out.rgba.data(), 0, nullptr))
        throw Error(path, std::string("damaged PNG: ") + image.message);
    return out;
}

}  // namespace multirig
