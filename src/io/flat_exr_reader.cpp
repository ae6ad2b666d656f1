#include "multirig/io/flat_exr_reader.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfPartType.h>
#include <ImfInputPart.h>
#include <ImfMultiPartInputFile.h>

#include <filesystem>

#include "multirig/base/error.h"
#include "multirig/io/exr_box.h"
#include "multirig/io/exr_header_check.h"
#include "multirig/io/exr_reader.h"

namespace multirig {

FlatImage read_flat_exr(const std::string& path, const std::string& view) {
    if (!std::filesystem::exists(path)) throw Error(path, "no such file");
    check_exr_headers(path);
    try {
        Imf::MultiPartInputFile file(path.c_str());
        int part = -1;
        for (int p = 0; p < file.parts(); ++p) {
            const Imf::Header& h = file.header(p);
            if (view.empty() || (h.hasView() && h.view() == view)) {
                part = p;
                break;
            }
        }
        if (part < 0) throw Error(path, "has no view '" + view + "'");
        const Imf::Header& h = file.header(part);
        if (h.hasType() && (h.type() == Imf::DEEPSCANLINE || h.type() == Imf::DEEPTILE))
            throw Error(path, "is a deep image, not a flat one");
        std::vector<ChannelSpec> specs;
        for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
            if (it.channel().type == Imf::UINT) continue;
            specs.push_back({it.name(), it.channel().type == Imf::HALF ? SampleType::Half
                                                                        : SampleType::Float});
        }
        Bounds data = to_bounds(h.dataWindow());
        FlatImage img = make_flat_image(to_bounds(h.displayWindow()), data, specs);
        Imf::InputPart in(file, part);
        Imf::FrameBuffer fb;
        const size_t xs = sizeof(float), ys = xs * size_t(data.width());
        for (auto& c : img.channels) {
            char* base = reinterpret_cast<char*>(c.values.data()) -
                         (ptrdiff_t(data.x0) * ptrdiff_t(xs) + ptrdiff_t(data.y0) * ptrdiff_t(ys));
            fb.insert(c.spec.name, Imf::Slice(Imf::FLOAT, base, xs, ys));
        }
        in.setFrameBuffer(fb);
        if (!data.empty()) in.readPixels(data.y0, data.y1 - 1);
        return img;
    } catch (const Error&) {
        throw;
    } catch (...) {
        rethrow_exr_error(path, "cannot read");
    }
}

}  // namespace multirig
