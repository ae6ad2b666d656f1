#include "multirig/pipeline/compositor.h"
#include "multirig/deep/flatten.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "multirig/deep/deep_sample_rules.h"
#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/stereo/rig_config.h"
#include "multirig/blend/view_mix.h"

namespace multirig {

namespace {

using Inputs = std::vector<std::array<const DeepRows*, 2>>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// OpenEXR's split rule (deep_sample_rules.h) for the fraction x of a volume sample's thickness;
// the whole sample (x >= 1) keeps its values exactly.
struct Piece {
    float alpha, colour_scale;
};
Piece piece_of(float a, double x) {
    if (x >= 1.0) return {a, 1.0f};
    return {split_alpha(a, x), split_colour_scale(a, x)};
}

std::string input_name(const std::vector<Rig>& rigs, size_t k, int eye) {
    return "rig '" + rigs[k].name + "' " + to_string(eye_at(eye));
}

// Where each input's channels go in the output.
struct ChannelMap {
    std::vector<std::pair<int, int>> colour;  // (input channel, output colour index)
    std::vector<std::pair<int, int>> ids;     // (input channel, output id index)
    int z = -1, zback = -1, alpha = -1;
};

struct Layout {
    std::vector<ChannelSpec> colours;  // colour channels, output order
    ChannelSpec alpha{"A", SampleType::Half};
    std::vector<ChannelSpec> ids;
    std::vector<std::array<ChannelMap, 2>> maps;
};

Layout make_layout(const std::vector<Rig>& rigs, const Inputs& inputs) {
    if (inputs.size() != rigs.size())
        throw Error("compositor", "got " + std::to_string(inputs.size()) + " inputs for " +
                                      std::to_string(rigs.size()) + " rigs");
    Layout L;
    L.maps.resize(inputs.size());
    bool alpha_float = false;
    auto find_or_add = [](std::vector<ChannelSpec>& list, const ChannelSpec& c) {
        for (size_t i = 0; i < list.size(); ++i)
            if (list[i].name == c.name) {
                if (c.type == SampleType::Float) list[i].type = SampleType::Float;
                return int(i);
            }
        list.push_back(c);
        return int(list.size() - 1);
    };
    for (size_t k = 0; k < inputs.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            const DeepRows* r = inputs[k][size_t(e)];
            if (!r) throw Error("compositor", input_name(rigs, k, e) + ": no input rows");
            ChannelMap& m = L.maps[k][size_t(e)];
            m.z = r->z_channel();
            m.zback = r->zback_channel();
            m.alpha = r->alpha_channel();
            if (m.z < 0) throw Error(input_name(rigs, k, e), "deep input has no Z channel");
            if (m.alpha < 0) throw Error(input_name(rigs, k, e), "deep input has no A channel");
            if (r->channels[size_t(m.alpha)].spec.type == SampleType::Float) alpha_float = true;
            for (int c : r->colour_channels())
                m.colour.push_back({c, find_or_add(L.colours, r->channels[size_t(c)].spec)});
            for (size_t c = 0; c < r->channels.size(); ++c)
                if (r->channels[c].is_uint())
                    m.ids.push_back({int(c), find_or_add(L.ids, r->channels[c].spec)});
        }
    if (alpha_float) L.alpha.type = SampleType::Float;
    return L;
}

// Per-thread work buffers of one row and eye.
struct RayWork {
    std::vector<OverAccumulator> acc;
    std::vector<RaySamples> deep;  // composited samples per ray (deep output)
    std::vector<char> active;
    std::vector<char> reached;  // active for the first blend
    std::vector<double> blend_alpha;  // sum of blend contributions' alpha per ray
    std::vector<std::vector<CastRayHit>> hits;
    RaySamples blend_hits, equivalents;
};

// The samples of pixel (i, y) of `rows` in the depth range [lo, hi), composited onto acc in
// (Z, ZBack) order of the clipped pieces: clipping a volume's front to lo can move it behind a
// point sample at lo, which then comes first (OpenEXR: a point at a volume's front goes first).
void add_segment(const DeepRows& rows, const ChannelMap& map, int rig, int i, int y, double lo,
                 double hi, OverAccumulator& acc, RaySamples* deep, RaySamples& tmp,
                 std::vector<uint32_t>& order) {
    if (acc.opaque() || !rows.region.contains(i, y)) return;
    const size_t p = rows.pixel_index(i, y);
    const float* Z = rows.channels[size_t(map.z)].values.data();
    const float* ZB = map.zback >= 0 ? rows.channels[size_t(map.zback)].values.data() : nullptr;
    const float* A = rows.channels[size_t(map.alpha)].values.data();
    tmp.reset(int(acc.colour.size()));
    bool clipped_front = false;
    for (uint64_t k = rows.offsets[p]; k < rows.offsets[p + 1]; ++k) {
        const double z = Z[k];
        if (z >= hi) break;  // sorted by Z
        const double zb = ZB ? double(ZB[k]) : z;
        RaySample s;
        s.rig = rig;
        s.sample = k;
        Piece piece{A[k], 1.0f};
        if (zb > z) {  // volume
            const double z0 = std::max(z, lo), z1 = std::min(zb, hi);
            if (!(z0 < z1)) continue;
            s.z = float(z0);
            s.zback = float(z1);
            clipped_front |= z0 > z;
            if (z0 > z || z1 < zb) piece = piece_of(A[k], (z1 - z0) / (zb - z));
        } else {
            if (!(z >= lo)) continue;
            s.z = s.zback = float(z);
        }
        s.alpha = piece.alpha;
        float* c = tmp.colour_of(tmp.push(s));
        for (auto [ic, oc] : map.colour)
            c[oc] = rows.channels[size_t(ic)].values[k] * piece.colour_scale;
    }
    order.resize(tmp.size());
    std::iota(order.begin(), order.end(), 0u);
    if (clipped_front)
        std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
            const RaySample &sa = tmp.samples[a], &sb = tmp.samples[b];
            return sa.z != sb.z ? sa.z < sb.z : sa.zback < sb.zback;
        });
    for (uint32_t q : order) {
        const float* c = tmp.colour_of(q);
        if (!acc.add(tmp.samples[q], c)) return;
        if (deep) {
            const size_t o = deep->push(tmp.samples[q]);
            std::copy(c, c + deep->colours, deep->colour_of(o));
        }
    }
}

DeepRows join_rows(std::vector<DeepRows>& parts, const std::vector<ChannelSpec>& specs,
                   Bounds region) {
    DeepRows out;
    out.region = region;
    out.sorted = true;
    for (const ChannelSpec& s : specs) out.channels.push_back(DeepChannel{s, {}, {}});
    size_t total = 0;
    for (const DeepRows& p : parts) total += p.total_samples();
    out.offsets.reserve(region.area() + 1);
    for (DeepChannel& c : out.channels) (c.is_uint() ? c.ids.reserve(total) : c.values.reserve(total));
    for (const DeepRows& p : parts) {
        const uint64_t base = out.offsets.back();
        for (size_t i = 1; i < p.offsets.size(); ++i) out.offsets.push_back(base + p.offsets[i]);
        for (size_t c = 0; c < out.channels.size(); ++c) {
            auto& dst = out.channels[c];
            const auto& src = p.channels[c];
            if (dst.is_uint())
                dst.ids.insert(dst.ids.end(), src.ids.begin(), src.ids.end());
            else
                dst.values.insert(dst.values.end(), src.values.begin(), src.values.end());
        }
    }
    return out;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Compositor::Compositor(const Camera& camera, std::vector<Rig> rigs, std::vector<BlendSettings> blends,
                       CompositorOptions options, const std::string& where)
    : camera_(camera), rigs_(std::move(rigs)), blends_(std::move(blends)), options_(options) {
    if (rigs_.empty()) throw Error(json_path(where, "rigs"), "at least one rig is needed");
    warnings_ = validate_blends(camera_, rigs_, blends_, options_.allow_inconsistent, where);
    for (size_t m = 0; m < blends_.size(); ++m)
        geometries_.emplace_back(camera_, rigs_[m], rigs_[m + 1], blends_[m]);
    EngineOptions eo;
    eo.quadtree_depth = options_.quadtree_depth;
    engine_ = make_engine(options_.engine, eo);
}

std::vector<ChannelSpec> Compositor::output_channels(const Inputs& inputs) const {
    Layout L = make_layout(rigs_, inputs);
    std::vector<ChannelSpec> out = L.colours;
    out.push_back(L.alpha);
    out.push_back({"Z", SampleType::Float});
    if (options_.parallax_channel) out.push_back({"parallax", SampleType::Float});
    return out;
}

std::vector<ChannelSpec> Compositor::deep_output_channels(const Inputs& inputs) const {
    Layout L = make_layout(rigs_, inputs);
    std::vector<ChannelSpec> out = L.colours;
    out.push_back(L.alpha);
    out.push_back({"Z", SampleType::Float});
    out.push_back({"ZBack", SampleType::Float});
    out.insert(out.end(), L.ids.begin(), L.ids.end());
    return out;
}

std::vector<std::string> Compositor::channel_warnings(const Inputs& inputs) const {
    Layout L = make_layout(rigs_, inputs);
    if (L.ids.empty()) return {};
    std::string names;
    for (const ChannelSpec& c : L.ids) names += (names.empty() ? "" : ", ") + c.name;
    return {"unsigned-int channels (" + names +
            ") are dropped from flat output (kept in deep output)"};
}

void Compositor::composite_rows(const Inputs& inputs, int y0, int y1, std::array<EyeRows, 2>& out,
                                CompositeStats& stats) const {
    const Layout L = make_layout(rigs_, inputs);
    const int W = camera_.width;
    const int nc = int(L.colours.size());
    const size_t nb = blends_.size();
    for (size_t k = 0; k < inputs.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            const DeepRows& r = *inputs[k][size_t(e)];
            const Bounds need{0, y0, W, y1};
            if (r.region.intersect(need) != need)
                throw Error(input_name(rigs_, k, e),
                            "input rows " + r.region.to_string() + " do not cover " +
                                need.to_string());
            if (!r.sorted)
                throw Error(input_name(rigs_, k, e), "input rows are not sorted by (Z, ZBack)");
        }

    const std::vector<ChannelSpec> flat_specs = output_channels(inputs);
    const std::vector<ChannelSpec> deep_specs =
        options_.deep_output ? deep_output_channels(inputs) : std::vector<ChannelSpec>{};
    const int fa = nc, fz = nc + 1, fp = options_.parallax_channel ? nc + 2 : -1;
    const Bounds display{0, 0, W, camera_.height};
    const Bounds data{0, y0, W, y1};
    for (int e = 0; e < 2; ++e) {
        out[size_t(e)].flat = make_flat_image(display, data, flat_specs);
        out[size_t(e)].deep.reset();
    }
    if (y1 <= y0) return;

    const int rows = y1 - y0;
    std::vector<CompositeStats> row_stats(static_cast<size_t>(rows));
    std::array<std::vector<DeepRows>, 2> deep_parts;
    if (options_.deep_output)
        for (auto& d : deep_parts) d.resize(size_t(rows));

    parallel_rows(y0, y1, options_.threads, [&](int y) {
        CompositeStats& st = row_stats[size_t(y - y0)];
        RayWork w;
        w.acc.resize(size_t(W));
        w.active.assign(size_t(W), 0);
        w.blend_alpha.assign(size_t(W), 0.0);
        if (options_.deep_output) w.deep.resize(size_t(W));
        RaySamples tmp;
        std::vector<uint32_t> seg_order;
        for (int ei = 0; ei < 2; ++ei) {
            const Eye eye = eye_at(ei);
            auto t0 = std::chrono::steady_clock::now();
            double engine_s = 0;
            for (int i = 0; i < W; ++i) {
                w.acc[size_t(i)].reset(nc);
                w.blend_alpha[size_t(i)] = 0.0;
                if (options_.deep_output) w.deep[size_t(i)].reset(nc);
            }
            auto deep_of = [&](int i) { return options_.deep_output ? &w.deep[size_t(i)] : nullptr; };
            // Front segment.
            const double front_end = nb ? blends_[0].start : kInf;
            for (int i = 0; i < W; ++i)
                add_segment(*inputs[0][size_t(ei)], L.maps[0][size_t(ei)], 0, i, y, -kInf,
                            front_end, w.acc[size_t(i)], deep_of(i), tmp, seg_order);
            for (size_t m = 0; m < nb; ++m) {
                const BlendGeometry& g = geometries_[m];
                uint64_t active_count = 0;
                for (int i = 0; i < W; ++i) {
                    w.active[size_t(i)] = !w.acc[size_t(i)].opaque();
                    active_count += w.active[size_t(i)] ? 1 : 0;
                }
                if (m == 0) {
                    st.rays_opaque_before_blend += uint64_t(W) - active_count;
                    w.reached = w.active;
                }
                const SliceInputs si{inputs[m][size_t(ei)], inputs[m + 1][size_t(ei)], y, eye};
                auto te = std::chrono::steady_clock::now();
                engine_->slice_hits(g, si, w.active, w.hits, st.engine);
                engine_s += seconds_since(te);
                for (int i = 0; i < W; ++i) {
                    if (!w.active[size_t(i)]) continue;
                    const double s = i + 0.5;
                    const auto& hits = w.hits[size_t(i)];
                    w.blend_hits.reset(nc);
                    for (const CastRayHit& h : hits) {
                        const size_t k = m + size_t(h.side);
                        const DeepRows& r = *si.side(h.side);
                        const ChannelMap& map = L.maps[k][size_t(ei)];
                        const double z = r.channels[size_t(map.z)].values[h.sample];
                        const double zb =
                            map.zback >= 0 ? double(r.channels[size_t(map.zback)].values[h.sample])
                                           : z;
                        const float a = r.channels[size_t(map.alpha)].values[h.sample];
                        Piece piece{a, 1.0f};
                        if (zb > z) piece = piece_of(a, (double(h.z1) - double(h.z0)) / (zb - z));
                        const double zr = 0.5 * (double(h.z0) + double(h.z1));
                        const int other = g.column_of(1 - h.side, eye, s, zr);
                        RaySample rs;
                        rs.z = h.z0;
                        rs.zback = h.z1;
                        rs.alpha = piece.alpha;
                        rs.side = h.side;
                        rs.weight = g.framed_weight(h.side, h.z0, h.z1, piece.alpha,
                                                    other >= 0 && other < W);
                        rs.rig = int32_t(k);
                        rs.sample = h.sample;
                        const size_t o = w.blend_hits.push(rs);
                        float* c = w.blend_hits.colour_of(o);
                        for (auto [ic, oc] : map.colour)
                            c[oc] = r.channels[size_t(ic)].values[h.sample] * piece.colour_scale;
                    }
                    w.equivalents.reset(nc);
                    const IntervalTotals tot =
                        mix_blend_interval(blends_[m].alpha, w.blend_hits, w.equivalents);
                    w.blend_alpha[size_t(i)] += tot.alpha;
                    OverAccumulator& acc = w.acc[size_t(i)];
                    for (size_t q = 0; q < w.equivalents.size(); ++q) {
                        if (!acc.add(w.equivalents.samples[q], w.equivalents.colour_of(q))) break;
                        if (RaySamples* d = deep_of(i)) {
                            const size_t o = d->push(w.equivalents.samples[q]);
                            std::copy(w.equivalents.colour_of(q), w.equivalents.colour_of(q) + nc,
                                      d->colour_of(o));
                        }
                    }
                }
                // Middle segment (or back segment after the last blend).
                const double seg_end = m + 1 < nb ? blends_[m + 1].start : kInf;
                for (int i = 0; i < W; ++i)
                    add_segment(*inputs[m + 1][size_t(ei)], L.maps[m + 1][size_t(ei)], int(m + 1),
                                i, y, blends_[m].end, seg_end, w.acc[size_t(i)], deep_of(i), tmp, seg_order);
            }
            // Flat output.
            FlatImage& flat = out[size_t(ei)].flat;
            for (int i = 0; i < W; ++i) {
                const OverAccumulator& acc = w.acc[size_t(i)];
                for (int c = 0; c < nc; ++c) flat.at(c, i, y) = float(acc.colour[size_t(c)]);
                flat.at(fa, i, y) = float(acc.alpha);
                flat.at(fz, i, y) = acc.has_first ? acc.first_z : kEmptyDepth;  // as flatten()
                if (fp >= 0) {
                    double p = 0.0;
                    if (acc.has_first) {
                        const double z = acc.first_z;
                        size_t m = 0;
                        while (m < nb && !(z < blends_[m].end)) ++m;
                        p = m < nb ? geometries_[m].composite_parallax(z)
                                   : rigs_.back().parallax(camera_, z);
                    }
                    flat.at(fp, i, y) = float(p);
                }
                ++st.rays;
                if (nb && w.reached[size_t(i)] && w.blend_alpha[size_t(i)] == 0.0)
                    ++st.rays_blend_empty;
                st.samples_composited += acc.taken;
                if (acc.opaque()) ++st.early_exits;
            }
            st.engine_seconds += engine_s;
            st.composite_seconds += seconds_since(t0) - engine_s;
            if (!options_.deep_output) continue;
            // Deep output: one DeepRows per row, joined below in row order.
            DeepRowsBuilder b(Bounds{0, y, W, y + 1}, deep_specs);
            const int dz = nc + 1, dzb = nc + 2, did = nc + 3;
            std::vector<uint32_t> order;
            for (int i = 0; i < W; ++i) {
                const RaySamples& d = w.deep[size_t(i)];
                order.resize(d.size());
                std::iota(order.begin(), order.end(), 0u);
                std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t c) {
                    const RaySample &sa = d.samples[a], &sc = d.samples[c];
                    return sa.z != sc.z ? sa.z < sc.z : sa.zback < sc.zback;
                });
                for (uint32_t q : order) {
                    const RaySample& s = d.samples[q];
                    const size_t o = b.add_sample();
                    const float* c = d.colour_of(q);
                    for (int k = 0; k < nc; ++k) b.set(k, o, c[k]);
                    b.set(nc, o, s.alpha);
                    b.set(dz, o, s.z);
                    b.set(dzb, o, s.zback);
                    if (s.rig >= 0) {
                        const DeepRows& src = *inputs[size_t(s.rig)][size_t(ei)];
                        for (auto [ic, oc] : L.maps[size_t(s.rig)][size_t(ei)].ids)
                            b.set_id(did + oc, o, src.channels[size_t(ic)].ids[s.sample]);
                    }
                }
                b.end_pixel();
            }
            deep_parts[size_t(ei)][size_t(y - y0)] = std::move(b).finish();
        }
    });
    for (auto& rs : row_stats) stats.add(rs);
    if (options_.deep_output)
        for (int e = 0; e < 2; ++e)
            out[size_t(e)].deep = join_rows(deep_parts[size_t(e)], deep_specs, data);
}

}  // namespace multirig
