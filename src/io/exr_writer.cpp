#include "multirig/io/exr_writer.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineOutputPart.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>
#include <unistd.h>

#include <cassert>
#include <cerrno>
#include <cstring>
#include <set>
#include <stdexcept>

#include "multirig/base/error.h"
#include "multirig/io/core_flat_writer.h"
#include "multirig/io/exr_box.h"
#include "multirig/io/exr_header_patch.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/output_file.h"

namespace multirig {

bool is_structural_attribute(const std::string& name) {
    static const std::set<std::string> names = {
        "channels",  "compression",   "dataWindow",     "displayWindow",  "lineOrder",
        "tiles",     "type",          "name",           "view",           "multiView",
        "chunkCount", "version",      "deepImageState", "maxSamplesPerPixel", "preview",
        "envmap",    "dwaCompressionLevel"};
    return names.count(name) > 0;
}

const ExrCamera* ExrAttributes::camera_of(const std::string& view) const {
    if (const auto it = view_cameras.find(view); it != view_cameras.end()) return &it->second;
    return camera ? &*camera : nullptr;
}

namespace {

char* slice_base(const void* data, int x0, int y0, size_t x_stride, size_t y_stride) {
    auto p = reinterpret_cast<uintptr_t>(data);
    p -= uintptr_t(intptr_t(x0) * intptr_t(x_stride) + intptr_t(y0) * intptr_t(y_stride));
    return reinterpret_cast<char*>(p);
}

Imf::PixelType pixel_type(SampleType t) {
    switch (t) {
        case SampleType::Uint: return Imf::UINT;
        case SampleType::Half: return Imf::HALF;
        default: return Imf::FLOAT;
    }
}

// Bounds::to_string() trips a GCC 12 -Wrestrict false positive when inlined here.
std::string box_text(const Bounds& b) {
    std::string s;
    s += "[" + std::to_string(b.x0);
    s += "," + std::to_string(b.x1);
    s += ")x[" + std::to_string(b.y0);
    s += "," + std::to_string(b.y1);
    s += ")";
    return s;
}

// What every writer refuses before it creates a file.
void check_flat_layout(const std::string& path, Bounds display, Bounds data, const std::vector<ChannelSpec>& channels) {
    if (display.empty()) throw Error(path, "cannot write an empty display window");
    if (data.empty()) throw Error(path, "cannot write an empty data window");
    for (const auto& c : channels)
        if (c.type == SampleType::Uint)
            throw Error(path, "channel " + c.name + ": unsigned-int channels are not written to flat images");
    if (channels.empty()) throw Error(path, "no channels to write");
}

// OpenEXR's C++ writers open a file by name; given this stream they write through the descriptor
// of the temporary OutputFile created exclusively (not owned), never reopening a name.
class FdOStream : public Imf::OStream {
  public:
    FdOStream(int fd, const std::string& path) : Imf::OStream(path.c_str()), fd_(fd) {}
    void write(const char c[], int n) override {
        if (n < 0 || !write_all(fd_, c, size_t(n)))
            throw std::runtime_error(std::string("cannot write: ") + std::strerror(errno));
        pos_ += uint64_t(n);
    }
    uint64_t tellp() override { return pos_; }
    void seekp(uint64_t pos) override {
        if (::lseek(fd_, off_t(pos), SEEK_SET) < 0)
            throw std::runtime_error(std::string("cannot seek: ") + std::strerror(errno));
        pos_ = pos;
    }

  private:
    int fd_;
    uint64_t pos_ = 0;
};

}  // namespace

// One file of one or more parts, all flat or all deep scanline, written row block by row block.
class ExrPartsWriter {
public:
    ExrPartsWriter(const std::string& path, Bounds display, std::vector<ExrView> views,
                   std::vector<ChannelSpec> channels, const ExrAttributes& attributes, bool deep,
                   bool tidy)
        : path_(path), out_(path), views_(std::move(views)),
          channels_(std::move(channels)) {
        assert(!views_.empty());
        if (display.empty()) throw Error(path, "cannot write an empty display window");
        for (const auto& c : channels_) {
            if (!deep && c.type == SampleType::Uint)
                throw Error(path, "channel " + c.name + ": unsigned-int channels are not written to flat images");
        }
        if (channels_.empty()) throw Error(path, "no channels to write");
        std::vector<Imf::Header> headers;
        for (const auto& v : views_) {
            if (v.data_window.empty())
                throw Error(path, "cannot write an empty data window" +
                                      (v.name.empty() ? std::string() : " (view " + v.name + ")"));
            Imf::Header h(to_box(display), to_box(v.data_window));
            if (attributes.pass_on)
                for (auto it = attributes.pass_on->begin(); it != attributes.pass_on->end(); ++it)
                    if (!is_structural_attribute(it.name())) h.insert(it.name(), it.attribute());
            for (const auto& [k, s] : attributes.strings) h.insert(k, Imf::StringAttribute(s));
            for (const auto& [k, x] : attributes.numbers) h.insert(k, Imf::DoubleAttribute(x));
            if (const ExrCamera* cam = attributes.camera_of(v.name)) add_exr_camera(h, *cam);
            h.compression() = deep ? Imf::ZIPS_COMPRESSION : Imf::ZIP_COMPRESSION;
            h.lineOrder() = Imf::INCREASING_Y;
            for (const auto& c : channels_) h.channels().insert(c.name, Imf::Channel(pixel_type(c.type)));
            h.setType(deep ? Imf::DEEPSCANLINE : Imf::SCANLINEIMAGE);
            if (!v.name.empty()) {
                h.setName(v.name);
                h.setView(v.name);
            }
            if (deep && tidy) Imf::addDeepImageState(h, Imf::DIS_TIDY);
            headers.push_back(std::move(h));
            next_row_.push_back(v.data_window.y0);
        }
        try {
            stream_ = std::make_unique<FdOStream>(out_.fd(), path);
            file_ = std::make_unique<Imf::MultiPartOutputFile>(
                *stream_, headers.data(), int(headers.size()), false, Imf::globalThreadCount());
        } catch (...) {
            rethrow_exr_error(path, "cannot write");
        }
    }

    ~ExrPartsWriter() {
        try {
            file_.reset();
        } catch (...) {
        }
    }  // OutputFile removes the temporary file unless committed

    void check_block(size_t part, const Bounds& block) {
        if (part >= views_.size()) throw Error(path_, "no part " + std::to_string(part));
        const Bounds& dw = views_[part].data_window;
        if (block.x0 != dw.x0 || block.x1 != dw.x1 || block.y0 != next_row_[part] ||
            block.y1 > dw.y1 || block.empty())
            throw Error(path_, "row block " + box_text(block) + " does not continue data window " +
                                   box_text(dw) + " at row " + std::to_string(next_row_[part]));
    }

    void write_flat(size_t part, const FlatImage& block) {
        const Bounds& b = block.data_window;
        check_block(part, b);
        Imf::FrameBuffer fb;
        // OpenEXR 3.1 does not narrow float to half on write: half channels are converted here.
        std::vector<std::vector<Imath::half>> halves(channels_.size());
        for (size_t k = 0; k < channels_.size(); ++k) {
            const auto& c = channels_[k];
            int i = block.find(c.name);
            if (i < 0) throw Error(path_, "row block has no channel " + c.name);
            const auto& v = block.channels[size_t(i)].values;
            if (v.size() != b.area()) throw Error(path_, "channel " + c.name + " has the wrong size");
            if (c.type == SampleType::Half) {
                halves[k].assign(v.begin(), v.end());
                const size_t ys = sizeof(Imath::half) * size_t(b.width());
                fb.insert(c.name, Imf::Slice(Imf::HALF, slice_base(halves[k].data(), b.x0, b.y0, 2, ys), 2, ys));
            } else {
                const size_t ys = sizeof(float) * size_t(b.width());
                fb.insert(c.name, Imf::Slice(Imf::FLOAT, slice_base(v.data(), b.x0, b.y0, 4, ys), 4, ys));
            }
        }
        try {
            Imf::OutputPart p(*file_, int(part));
            p.setFrameBuffer(fb);
            p.writePixels(b.height());
        } catch (...) {
            rethrow_exr_error(path_, "cannot write");
        }
        next_row_[part] = b.y1;
    }

    void write_deep(size_t part, const DeepRows& block) {
        const Bounds& b = block.region;
        check_block(part, b);
        const size_t area = b.area();
        if (block.offsets.size() != area + 1) throw Error(path_, "row block offsets do not match its region");
        std::vector<uint32_t> counts(area);
        for (size_t p = 0; p < area; ++p) counts[p] = uint32_t(block.offsets[p + 1] - block.offsets[p]);
        Imf::DeepFrameBuffer fb;
        const size_t cys = sizeof(uint32_t) * size_t(b.width());
        fb.insertSampleCountSlice(
            Imf::Slice(Imf::UINT, slice_base(counts.data(), b.x0, b.y0, 4, cys), 4, cys));
        std::vector<std::vector<char*>> ptrs(channels_.size());
        // OpenEXR's deep writer does not convert float -> half: narrow half channels here.
        std::vector<std::vector<Imath::half>> halves(channels_.size());
        const size_t pys = sizeof(char*) * size_t(b.width());
        for (size_t k = 0; k < channels_.size(); ++k) {
            const auto& c = channels_[k];
            int i = block.find(c.name);
            if (i < 0) throw Error(path_, "row block has no channel " + c.name);
            const DeepChannel& ch = block.channels[size_t(i)];
            const bool u = ch.is_uint();
            if ((c.type == SampleType::Uint) != u)
                throw Error(path_, "channel " + c.name + ": uint and float data cannot be converted");
            if ((u ? ch.ids.size() : ch.values.size()) != block.total_samples())
                throw Error(path_, "channel " + c.name + " has the wrong number of samples");
            const char* base = u ? reinterpret_cast<const char*>(ch.ids.data())
                                 : reinterpret_cast<const char*>(ch.values.data());
            size_t size = 4;
            if (c.type == SampleType::Half) {
                halves[k].assign(ch.values.begin(), ch.values.end());
                base = reinterpret_cast<const char*>(halves[k].data());
                size = sizeof(Imath::half);
            }
            ptrs[k].resize(area);
            for (size_t p = 0; p < area; ++p)
                ptrs[k][p] = const_cast<char*>(base) + block.offsets[p] * size;
            fb.insert(c.name, Imf::DeepSlice(pixel_type(c.type),
                                             slice_base(ptrs[k].data(), b.x0, b.y0, sizeof(char*), pys),
                                             sizeof(char*), pys, int(size)));
        }
        try {
            Imf::DeepScanLineOutputPart p(*file_, int(part));
            p.setFrameBuffer(fb);
            p.writePixels(b.height());
        } catch (...) {
            rethrow_exr_error(path_, "cannot write");
        }
        next_row_[part] = b.y1;
    }

    void close() {
        if (!file_) return;
        for (size_t p = 0; p < views_.size(); ++p)
            if (next_row_[p] != views_[p].data_window.y1)
                throw Error(path_, "finished after row " + std::to_string(next_row_[p]) +
                                       " of data window " + box_text(views_[p].data_window));
        try {
            file_.reset();  // writes the offset tables and closes the file
        } catch (...) {
            rethrow_exr_error(path_, "cannot write");
        }
    }

    void finish() {
        close();
        out_.commit();
    }

    void patch_doubles(const std::map<std::string, double>& numbers) {
        if (file_) throw Error(path_, "attributes set before the file is closed");
        patch_exr_doubles(out_.fd(), path_, numbers);
    }

    size_t parts() const { return views_.size(); }

private:
    std::string path_;
    OutputFile out_;
    std::vector<ExrView> views_;
    std::vector<ChannelSpec> channels_;
    std::vector<int> next_row_;
    std::unique_ptr<FdOStream> stream_;
    std::unique_ptr<Imf::MultiPartOutputFile> file_;  // before stream_ in destruction
};

// ---------------------------------------------------------------------------------------------

FlatExrWriter::FlatExrWriter(const std::string& path, Bounds display_window, Bounds data_window,
                             std::vector<ChannelSpec> channels, const ExrAttributes& attributes,
                             int threads)
    : out_(std::make_unique<OutputFile>(path)) {
    check_flat_layout(path, display_window, data_window, channels);
    w_ = std::make_unique<CoreFlatWriter>(out_->fd(), path, display_window, data_window,
                                          std::move(channels), attributes, threads);
}
FlatExrWriter::~FlatExrWriter() { w_.reset(); }  // before out_ removes the unfinished file
void FlatExrWriter::write_rows(const FlatImage& block) { w_->write_rows(block); }
void FlatExrWriter::close() { w_->close(); }
void FlatExrWriter::patch_doubles(const std::map<std::string, double>& numbers) {
    patch_exr_doubles(out_->fd(), out_->final_path().string(), numbers);
}
void FlatExrWriter::finish() {
    close();
    out_->commit();
}

static std::vector<ChannelSpec> flat_specs(const FlatImage& image) {
    std::vector<ChannelSpec> specs;
    for (const auto& c : image.channels) specs.push_back(c.spec);
    return specs;
}

void write_flat_exr(const std::string& path, const FlatImage& image, const ExrAttributes& attributes) {
    FlatExrWriter w(path, image.display_window, image.data_window, flat_specs(image), attributes);
    w.write_rows(image);
    w.finish();
}

MultiViewExrWriter::MultiViewExrWriter(const std::string& path, Bounds display_window,
                                       Bounds data_window, std::vector<ChannelSpec> channels,
                                       const ExrAttributes& attributes)
    : w_(std::make_unique<ExrPartsWriter>(
          path, display_window,
          std::vector<ExrView>{{"left", data_window}, {"right", data_window}}, std::move(channels),
          attributes, false, false)) {}
MultiViewExrWriter::~MultiViewExrWriter() = default;
void MultiViewExrWriter::write_rows(const FlatImage& left, const FlatImage& right) {
    w_->write_flat(0, left);
    w_->write_flat(1, right);
}
void MultiViewExrWriter::close() { w_->close(); }
void MultiViewExrWriter::patch_doubles(const std::map<std::string, double>& numbers) {
    w_->patch_doubles(numbers);
}
void MultiViewExrWriter::finish() { w_->finish(); }

void write_flat_exr_views(const std::string& path, const FlatImage& left, const FlatImage& right,
                          const ExrAttributes& attributes) {
    if (!(left.data_window == right.data_window))
        throw Error(path, "left and right views have different data windows");
    MultiViewExrWriter w(path, left.display_window, left.data_window, flat_specs(left), attributes);
    w.write_rows(left, right);
    w.finish();
}

DeepExrWriter::DeepExrWriter(const std::string& path, Bounds display_window, Bounds data_window,
                             std::vector<ChannelSpec> channels, const ExrAttributes& attributes,
                             bool tidy)
    : w_(std::make_unique<ExrPartsWriter>(path, display_window,
                                          std::vector<ExrView>{{"", data_window}},
                                          std::move(channels), attributes, true, tidy)) {}
DeepExrWriter::DeepExrWriter(const std::string& path, Bounds display_window,
                             std::vector<ExrView> views, std::vector<ChannelSpec> channels,
                             const ExrAttributes& attributes, bool tidy)
    : w_(std::make_unique<ExrPartsWriter>(path, display_window, std::move(views),
                                          std::move(channels), attributes, true, tidy)) {}
DeepExrWriter::~DeepExrWriter() = default;
void DeepExrWriter::write_rows(const DeepRows& block, size_t part) { w_->write_deep(part, block); }
void DeepExrWriter::close() { w_->close(); }
void DeepExrWriter::patch_doubles(const std::map<std::string, double>& numbers) {
    w_->patch_doubles(numbers);
}
void DeepExrWriter::finish() { w_->finish(); }

void write_deep_exr(const std::string& path, const DeepRows& rows, Bounds display_window,
                    const ExrAttributes& attributes, bool tidy) {
    DeepExrWriter w(path, display_window, rows.region, rows.specs(), attributes, tidy);
    w.write_rows(rows);
    w.finish();
}

void write_deep_exr_views(const std::string& path, const DeepRows& left, const DeepRows& right,
                          Bounds display_window, const ExrAttributes& attributes, bool tidy) {
    if (left.specs() != right.specs())
        throw Error(path, "left and right views have different channels");
    DeepExrWriter w(path, display_window, {{"left", left.region}, {"right", right.region}},
                    left.specs(), attributes, tidy);
    w.write_rows(left, 0);
    w.write_rows(right, 1);
    w.finish();
}

}  // namespace multirig
