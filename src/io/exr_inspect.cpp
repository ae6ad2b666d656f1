#include "multirig/io/exr_inspect.h"

#include <OpenEXR/ImfAttribute.h>
#include <OpenEXR/ImfBoxAttribute.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfCompressionAttribute.h>
#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfLineOrderAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfRationalAttribute.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>
#include <OpenEXR/ImfTimeCodeAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_box.h"
#include "multirig/io/exr_core_file.h"
#include "multirig/io/exr_reader.h"

namespace multirig {

namespace {

const char* compression_name(Imf::Compression c) {
    switch (c) {
        case Imf::NO_COMPRESSION: return "none";
        case Imf::RLE_COMPRESSION: return "rle";
        case Imf::ZIPS_COMPRESSION: return "zips";
        case Imf::ZIP_COMPRESSION: return "zip";
        case Imf::PIZ_COMPRESSION: return "piz";
        case Imf::PXR24_COMPRESSION: return "pxr24";
        case Imf::B44_COMPRESSION: return "b44";
        case Imf::B44A_COMPRESSION: return "b44a";
        case Imf::DWAA_COMPRESSION: return "dwaa";
        case Imf::DWAB_COMPRESSION: return "dwab";
        default: return "unknown";
    }
}

std::string num(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

template <class V>
std::string vec_text(const V& v, int n) {
    std::string s(1, '(');
    for (int i = 0; i < n; ++i) {
        if (i) s.push_back(' ');
        s.append(num(double(v[i])));
    }
    s.push_back(')');
    return s;
}

std::string attribute_value(const Imf::Attribute& a) {
    using namespace Imf;
    if (auto* x = dynamic_cast<const StringAttribute*>(&a)) return x->value();
    if (auto* x = dynamic_cast<const IntAttribute*>(&a)) return std::to_string(x->value());
    if (auto* x = dynamic_cast<const FloatAttribute*>(&a)) return num(x->value());
    if (auto* x = dynamic_cast<const DoubleAttribute*>(&a)) return num(x->value());
    if (auto* x = dynamic_cast<const Box2iAttribute*>(&a))
        return vec_text(x->value().min, 2) + " - " + vec_text(x->value().max, 2);
    if (auto* x = dynamic_cast<const Box2fAttribute*>(&a))
        return vec_text(x->value().min, 2) + " - " + vec_text(x->value().max, 2);
    if (auto* x = dynamic_cast<const V2iAttribute*>(&a)) return vec_text(x->value(), 2);
    if (auto* x = dynamic_cast<const V2fAttribute*>(&a)) return vec_text(x->value(), 2);
    if (auto* x = dynamic_cast<const V3iAttribute*>(&a)) return vec_text(x->value(), 3);
    if (auto* x = dynamic_cast<const V3fAttribute*>(&a)) return vec_text(x->value(), 3);
    if (auto* x = dynamic_cast<const CompressionAttribute*>(&a)) return compression_name(x->value());
    if (auto* x = dynamic_cast<const LineOrderAttribute*>(&a))
        return x->value() == INCREASING_Y ? "increasingY" : x->value() == DECREASING_Y ? "decreasingY" : "randomY";
    if (auto* x = dynamic_cast<const DeepImageStateAttribute*>(&a)) {
        switch (x->value()) {
            case DIS_MESSY: return "messy";
            case DIS_SORTED: return "sorted";
            case DIS_NON_OVERLAPPING: return "non-overlapping";
            case DIS_TIDY: return "tidy";
            default: return "unknown";
        }
    }
    if (auto* x = dynamic_cast<const StringVectorAttribute*>(&a)) {
        std::string s;
        for (const auto& v : x->value()) s += (s.empty() ? "" : ", ") + v;
        return s;
    }
    if (auto* x = dynamic_cast<const RationalAttribute*>(&a))
        return std::to_string(x->value().n) + "/" + std::to_string(x->value().d);
    if (auto* x = dynamic_cast<const TileDescriptionAttribute*>(&a)) {
        const auto& t = x->value();
        return std::to_string(t.xSize) + "x" + std::to_string(t.ySize) +
               (t.mode == ONE_LEVEL ? " one level" : t.mode == MIPMAP_LEVELS ? " mipmap" : " ripmap");
    }
    if (auto* x = dynamic_cast<const M44fAttribute*>(&a)) {
        std::string s;
        for (int i = 0; i < 4; ++i) s += vec_text(x->value()[i], 4);
        return s;
    }
    if (auto* x = dynamic_cast<const ChromaticitiesAttribute*>(&a)) {
        const auto& c = x->value();
        return "red " + vec_text(c.red, 2) + " green " + vec_text(c.green, 2) + " blue " +
               vec_text(c.blue, 2) + " white " + vec_text(c.white, 2);
    }
    return "";
}

void gather_deep_stats(const std::string& path, int part, size_t max_memory,
                       std::optional<std::array<double, 2>> range, InspectedPart& out) {
    ReadOptions opt;
    opt.part_index = part;
    opt.max_memory = max_memory;
    opt.require_z_alpha = false;
    opt.trust_sorted_state = false;  // inspect reports what the file holds, not what it claims
    DeepExrReader reader(path, opt);
    DeepStatistics st;
    st.declared_sorted = reader.declared_sorted();
    if (range) st.in_range = DepthRangeCounts{(*range)[0], (*range)[1], 0, 0};
    const Bounds dw = reader.data_window();
    int block = 16;
    if (reader.is_tiled()) block = std::max(1, int(reader.header().tileDescription().ySize));
    bool have_depth = false;
    double zmin = 0, zmax = 0;
    for (int y = dw.y0; y < dw.y1; y += block) {
        Bounds rows{dw.x0, y, dw.x1, std::min(dw.y1, y + block)};
        ReadReport rep;
        DeepRows d = reader.read(rows, &rep);
        st.unsorted_pixels += rep.pixels_sorted;
        st.nan_z += rep.nan_z_dropped;
        st.alpha_out_of_range += rep.alpha_clamped;
        st.zback_before_z += rep.zback_fixed;
        st.total_samples += rep.samples_read;
        // Sample counts as stored (dropped NaN-Z samples included), for the histogram.
        // The reader reports the kept samples per pixel; add dropped ones back only in the total.
        const size_t area = d.region.area();
        for (size_t p = 0; p < area; ++p) {
            auto n = uint32_t(d.offsets[p + 1] - d.offsets[p]);
            st.histogram[n]++;
            st.max_per_pixel = std::max(st.max_per_pixel, n);
        }
        int z = d.z_channel(), zb = d.zback_channel();
        if (z >= 0) {
            const auto& zv = d.channels[size_t(z)].values;
            for (size_t s = 0; s < zv.size(); ++s) {
                double lo = zv[s], hi = zb >= 0 ? d.channels[size_t(zb)].values[s] : lo;
                if (!have_depth) {
                    zmin = lo;
                    zmax = hi;
                    have_depth = true;
                }
                zmin = std::min(zmin, lo);
                zmax = std::max(zmax, hi);
                if (hi > lo)
                    ++st.volume_samples;
                else
                    ++st.point_samples;
                if (DepthRangeCounts* r = st.in_range ? &*st.in_range : nullptr) {
                    if (hi > lo)
                        r->volume_samples += lo < r->z1 && hi > r->z0;
                    else
                        r->point_samples += lo >= r->z0 && lo < r->z1;
                }
            }
        }
    }
    st.has_depth = have_depth;
    st.depth_min = zmin;
    st.depth_max = zmax;
    st.mean_per_pixel = dw.area() ? double(st.total_samples) / double(dw.area()) : 0.0;
    out.deep_stats = st;
}

std::string box_text(const Bounds& b) {
    if (b.empty()) return "empty";
    std::string s = "(" + std::to_string(b.x0) + " " + std::to_string(b.y0) + ") - (";
    s += std::to_string(b.x1 - 1) + " " + std::to_string(b.y1 - 1) + "), ";
    s += std::to_string(b.width()) + " x " + std::to_string(b.height());
    return s;
}

nlohmann::json box_json(const Bounds& b) {
    // EXR's inclusive convention (what oiiotool/exrheader print) plus the size.
    return {{"min", {b.x0, b.y0}}, {"max", {b.x1 - 1, b.y1 - 1}}, {"width", b.width()}, {"height", b.height()}};
}

}  // namespace

Inspection inspect_exr(const std::string& path, size_t max_memory,
                       std::optional<std::array<double, 2>> depth_range) {
    Inspection ins;
    ins.path = path;
    // The reader's own opening checks (missing file, magic number, header, chunk tables).
    const ExrCoreFile file(path);
    for (int i = 0; i < file.parts(); ++i) {
        const Imf::Header& h = file.header(i);
        InspectedPart p;
        p.index = i;
        if (h.hasName()) p.name = h.name();
        if (h.hasView()) {
            p.view = h.view();
            if (std::find(ins.views.begin(), ins.views.end(), p.view) == ins.views.end())
                ins.views.push_back(p.view);
        }
        p.type = h.hasType() ? h.type() : (h.hasTileDescription() ? "tiledimage" : "scanlineimage");
        p.deep = p.type == Imf::DEEPSCANLINE || p.type == Imf::DEEPTILE;
        p.tiled = p.type == Imf::DEEPTILE || p.type == Imf::TILEDIMAGE;
        p.compression = compression_name(h.compression());
        p.display_window = to_bounds(h.displayWindow());
        p.data_window = to_bounds(h.dataWindow());
        for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
            Imf::PixelType t = it.channel().type;
            p.channels.push_back({it.name(), t == Imf::UINT ? SampleType::Uint
                                             : t == Imf::HALF ? SampleType::Half
                                                              : SampleType::Float});
        }
        if (Imf::hasMultiView(h)) {
            p.multi_view = Imf::multiView(h);
            for (const auto& v : p.multi_view)
                if (std::find(ins.views.begin(), ins.views.end(), v) == ins.views.end())
                    ins.views.push_back(v);
        }
        for (auto it = h.begin(); it != h.end(); ++it)
            p.attributes.push_back({it.name(), it.attribute().typeName(),
                                    std::string(it.name()) == "channels" ? "" : attribute_value(it.attribute())});
        if (p.deep) gather_deep_stats(path, i, max_memory, depth_range, p);
        ins.parts.push_back(std::move(p));
    }
    return ins;
}

std::string to_text(const Inspection& ins) {
    std::ostringstream o;
    o << ins.path << ": " << ins.parts.size() << (ins.parts.size() == 1 ? " part" : " parts");
    if (!ins.views.empty()) {
        o << ", views:";
        for (const auto& v : ins.views) o << " " << v;
    }
    o << "\n";
    for (const auto& p : ins.parts) {
        o << "part " << p.index;
        if (!p.name.empty()) o << " \"" << p.name << "\"";
        if (!p.view.empty()) o << " view " << p.view;
        o << ": " << (p.deep ? "deep " : "flat ") << (p.tiled ? "tiled" : "scanline") << ", "
          << p.compression << " compression\n";
        o << "  display window: " << box_text(p.display_window) << "\n";
        o << "  data window:    " << box_text(p.data_window) << "\n";
        o << "  channels (" << p.channels.size() << "):";
        for (const auto& c : p.channels) o << " " << c.name << " " << to_string(c.type) << ",";
        o.seekp(-1, std::ios_base::cur);
        o << "\n";
        if (p.deep_stats) {
            const auto& s = *p.deep_stats;
            char buf[256];
            std::snprintf(buf, sizeof buf, "  deep samples: %llu total, %.3f per pixel (mean), %u max\n",
                          (unsigned long long)s.total_samples, s.mean_per_pixel, s.max_per_pixel);
            o << buf;
            o << "  samples per pixel histogram:";
            for (const auto& [n, px] : s.histogram) o << " " << n << ":" << px;
            o << "\n";
            if (s.has_depth)
                o << "  depth range: " << num(s.depth_min) << " - " << num(s.depth_max) << "\n";
            else
                o << "  depth range: none (no Z channel or no samples)\n";
            o << "  point samples: " << s.point_samples << ", volume samples: " << s.volume_samples << "\n";
            if (s.in_range) {
                const double area = std::max(1.0, double(p.data_window.area()));
                std::snprintf(buf, sizeof buf,
                              "  in depths [%s, %s): point samples %llu (%.3f per pixel), volume "
                              "samples %llu (%.3f per pixel)\n",
                              num(s.in_range->z0).c_str(), num(s.in_range->z1).c_str(),
                              (unsigned long long)s.in_range->point_samples,
                              double(s.in_range->point_samples) / area,
                              (unsigned long long)s.in_range->volume_samples,
                              double(s.in_range->volume_samples) / area);
                o << buf;
            }
            o << "  pixels not sorted by depth: " << s.unsorted_pixels
              << (s.declared_sorted ? " (header declares sorted)" : "") << "\n";
            if (s.nan_z || s.alpha_out_of_range || s.zback_before_z)
                o << "  damaged samples: " << s.nan_z << " NaN/infinite Z, " << s.alpha_out_of_range
                  << " alpha outside [0, 1], " << s.zback_before_z << " ZBack < Z\n";
        }
        o << "  attributes:\n";
        for (const auto& a : p.attributes) {
            o << "    " << a.name << " (" << a.type << ")";
            if (!a.value.empty()) o << ": " << a.value;
            o << "\n";
        }
    }
    return o.str();
}

namespace {

// Names and attribute values are bytes of the file, and JSON text must be UTF-8 (nlohmann's
// dump() throws type_error.316 otherwise: found by fuzz/reader_fuzzer.cpp). nlohmann's own check
// decides: its dump replaces each byte that is not UTF-8 with U+FFFD, and parsing back gives
// the string.
std::string valid_utf8(const std::string& s) {
    const std::string quoted =
        nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    return nlohmann::json::parse(quoted).get<std::string>();
}

nlohmann::json valid_utf8(const std::vector<std::string>& list) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& s : list) a.push_back(valid_utf8(s));
    return a;
}

}  // namespace

nlohmann::json to_json(const Inspection& ins) {
    nlohmann::json j;
    j["path"] = valid_utf8(ins.path);
    j["views"] = valid_utf8(ins.views);
    j["parts"] = nlohmann::json::array();
    for (const auto& p : ins.parts) {
        nlohmann::json jp;
        jp["index"] = p.index;
        jp["name"] = valid_utf8(p.name);
        jp["view"] = valid_utf8(p.view);
        jp["type"] = valid_utf8(p.type);
        jp["deep"] = p.deep;
        jp["tiled"] = p.tiled;
        jp["compression"] = p.compression;
        jp["display_window"] = box_json(p.display_window);
        jp["data_window"] = box_json(p.data_window);
        jp["channels"] = nlohmann::json::array();
        for (const auto& c : p.channels)
            jp["channels"].push_back({{"name", valid_utf8(c.name)}, {"type", to_string(c.type)}});
        if (!p.multi_view.empty()) jp["multi_view"] = valid_utf8(p.multi_view);
        jp["attributes"] = nlohmann::json::array();
        for (const auto& a : p.attributes)
            jp["attributes"].push_back({{"name", valid_utf8(a.name)},
                                        {"type", valid_utf8(a.type)},
                                        {"value", valid_utf8(a.value)}});
        if (p.deep_stats) {
            const auto& s = *p.deep_stats;
            nlohmann::json d;
            d["total_samples"] = s.total_samples;
            d["mean_samples_per_pixel"] = s.mean_per_pixel;
            d["max_samples_per_pixel"] = s.max_per_pixel;
            nlohmann::json h = nlohmann::json::object();
            for (const auto& [n, px] : s.histogram) h[std::to_string(n)] = px;
            d["samples_per_pixel_histogram"] = h;
            if (s.has_depth) d["depth_range"] = {s.depth_min, s.depth_max};
            else d["depth_range"] = nullptr;
            d["point_samples"] = s.point_samples;
            d["volume_samples"] = s.volume_samples;
            d["unsorted_pixels"] = s.unsorted_pixels;
            d["declared_sorted"] = s.declared_sorted;
            d["nan_z_samples"] = s.nan_z;
            d["alpha_out_of_range_samples"] = s.alpha_out_of_range;
            d["zback_before_z_samples"] = s.zback_before_z;
            if (s.in_range) {
                // Per pixel: over the data window's area, as mean_samples_per_pixel.
                const double area = std::max(1.0, double(p.data_window.area()));
                const DepthRangeCounts& r = *s.in_range;
                d["in_depth_range"] = {
                    {"range", {r.z0, r.z1}},
                    {"point_samples", r.point_samples},
                    {"volume_samples", r.volume_samples},
                    {"point_samples_per_pixel", double(r.point_samples) / area},
                    {"volume_samples_per_pixel", double(r.volume_samples) / area}};
            }
            jp["deep"] = true;
            jp["deep_stats"] = d;
        }
        j["parts"].push_back(jp);
    }
    return j;
}

std::array<double, 2> parse_depth_range(const std::string& text, const std::string& where) {
    double a = 0, b = 0;
    char comma = 0, extra = 0;
    if (std::sscanf(text.c_str(), "%lf%c%lf%c", &a, &comma, &b, &extra) != 3 || comma != ',' ||
        !std::isfinite(a) || !std::isfinite(b) || !(a < b))
        throw Error(where, "must be Z0,Z1 with Z0 < Z1 (e.g. 20,60), not " + echoed(text));
    return {a, b};
}

size_t parse_byte_size(const std::string& text, const std::string& where) {
    std::string t = text;
    auto bad = [&]() {
        return Error(where, echoed(text) + " is not a size (e.g. 4G, 512M, 64K, 1000)");
    };
    if (t.empty()) throw bad();
    size_t pos = 0;
    double v;
    try {
        v = std::stod(t, &pos);
    } catch (...) {
        throw bad();
    }
    std::string unit = t.substr(pos);
    if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
    if (!unit.empty() && (unit.back() == 'i')) unit.pop_back();
    double mult = 1;
    if (unit.size() == 1) {
        switch (unit[0]) {
            case 'k': case 'K': mult = 1024.0; break;
            case 'm': case 'M': mult = 1024.0 * 1024; break;
            case 'g': case 'G': mult = 1024.0 * 1024 * 1024; break;
            case 't': case 'T': mult = 1024.0 * 1024 * 1024 * 1024; break;
            default: throw bad();
        }
    } else if (!unit.empty()) {
        throw bad();
    }
    double bytes = v * mult;
    if (!(bytes >= 1) || bytes > 1e18) throw bad();
    return size_t(bytes);
}

}  // namespace multirig
