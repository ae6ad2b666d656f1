#include "multirig/deep/deep_sample_rules.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>

#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"

namespace multirig {
namespace {

constexpr float kFloatMin = std::numeric_limits<float>::min();

float clamp01(float a) { return std::clamp(a, 0.0f, 1.0f); }

// NaN depths sort after everything (std::stable_sort needs a strict weak order).
inline float sort_key(float z) { return std::isnan(z) ? std::numeric_limits<float>::infinity() : z; }

// One pixel's samples [first, first + n) of a SampleDepths view (deep_rows.h).
struct PixelDepths {
    SampleDepths d;
    uint64_t first = 0;
    uint32_t n = 0;
    float front(uint32_t i) const { return d.front(first + i); }
    float back(uint32_t i) const { return std::max(front(i), raw_back(i)); }
    float raw_back(uint32_t i) const { return d.back(first + i); }
    bool less(uint32_t i, uint32_t j) const {
        float zi = sort_key(front(i)), zj = sort_key(front(j));
        if (zi != zj) return zi < zj;
        return sort_key(raw_back(i)) < sort_key(raw_back(j));
    }
};

PixelDepths depths_of(const DeepRows& rows, int zc, int zbc, size_t pixel) {
    const uint64_t first = rows.offsets[pixel];
    return {rows.depths(zc, zbc), first, uint32_t(rows.offsets[pixel + 1] - first)};
}

void require_z_and_a(const DeepRows& rows, const char* what) {
    if (rows.z_channel() < 0) throw Error("deep image", std::string(what) + " needs a Z channel");
    if (rows.alpha_channel() < 0)
        throw Error("deep image", std::string(what) + " needs an A channel");
    if (rows.channels[size_t(rows.z_channel())].is_uint() ||
        rows.channels[size_t(rows.alpha_channel())].is_uint() ||
        (rows.zback_channel() >= 0 && rows.channels[size_t(rows.zback_channel())].is_uint()))
        throw Error("deep image", "Z, ZBack and A must be half or float channels");
}

PixelDepths depths_of(const DeepRows& rows, size_t pixel) {
    return depths_of(rows, rows.z_channel(), rows.zback_channel(), pixel);
}

bool depths_tidy(const PixelDepths& d) {
    for (uint32_t i = 0; i < d.n; ++i)
        if (std::isnan(d.front(i))) return false;
    for (uint32_t i = 1; i < d.n; ++i) {
        uint32_t p = i - 1;
        if (d.less(i, p)) return false;
        float zp = d.front(p), bp = d.back(p), zi = d.front(i), bi = d.back(i);
        if (bp > zp) {  // previous is a volume: it must end at or before this one's front
            if (!(bp <= zi)) return false;
        } else if (bi <= zi) {  // two points: must not be at the same depth
            if (!(zp < zi)) return false;
        }
    }
    return true;
}

}  // namespace

SampleChannels::SampleChannels(const DeepRows& rows)
    : z(rows.z_channel()),
      zback(rows.zback_channel()),
      alpha(rows.alpha_channel()),
      colour(rows.colour_channels()) {
    for (size_t c = 0; c < rows.channels.size(); ++c)
        if (rows.channels[c].is_uint()) ids.push_back(int(c));
}

float split_alpha(float alpha, double fraction) {
    if (fraction <= 0.0) return 0.0f;
    if (fraction >= 1.0) return alpha;
    double a = clamp01(alpha);
    if (a >= 1.0) return 1.0f;
    if (a > kFloatMin) return float(-std::expm1(fraction * std::log1p(-a)));
    return float(a * fraction);
}

float split_colour_scale(float alpha, double fraction) {
    if (fraction <= 0.0) return 0.0f;
    if (fraction >= 1.0) return 1.0f;
    double a = clamp01(alpha);
    if (a >= 1.0) return 1.0f;
    if (a > kFloatMin) return float(-std::expm1(fraction * std::log1p(-a)) / a);
    return float(fraction);
}

SamplePiece split_volume(float alpha, double fraction) {
    if (fraction <= 0.0) return {0.0f, 0.0f};
    if (fraction >= 1.0) return {alpha, 1.0f};
    double a = clamp01(alpha);
    if (a >= 1.0) return {1.0f, 1.0f};
    if (a > kFloatMin) {
        const double e = -std::expm1(fraction * std::log1p(-a));
        return {float(e), float(e / a)};
    }
    return {float(a * fraction), float(fraction)};
}

PieceOpacity piece_opacity(double alpha) {
    if (!(alpha > 0.0)) return {alpha, 0.0};
    if (alpha >= 1.0) return {alpha, std::numeric_limits<double>::infinity()};
    return {alpha, -std::log1p(-alpha)};
}

double optical_depth(float alpha) { return piece_opacity(clamp01(alpha)).tau; }

SplitPlan plan_split(float alpha, double tau, double fraction) {
    const double a = clamp01(alpha);
    const bool exponential = fraction > 0.0 && fraction < 1.0 && a > kFloatMin && a < 1.0;
    return {fraction, exponential ? fraction * tau : 0.0, exponential};
}

SamplePiece finish_split(float alpha, double tau, const SplitPlan& plan, double e,
                         PieceOpacity& piece) {
    const double a = clamp01(alpha);
    if (plan.exponential) {
        piece = {e, plan.exponent};
        return {float(e), float(e / a)};
    }
    // Empty, whole, opaque, or too thin for the logarithm: split_volume's own cases.
    const SamplePiece s = split_volume(alpha, plan.fraction);
    piece = plan.fraction >= 1.0 ? PieceOpacity{a, tau} : piece_opacity(double(s.alpha));
    return s;
}

SamplePiece split_volume(float alpha, double tau, double fraction, PieceOpacity& piece) {
    const SplitPlan plan = plan_split(alpha, tau, fraction);
    return finish_split(alpha, tau, plan, split_exponential(plan), piece);
}

SamplePiece cut_volume(float alpha, double z, double zback, double z0, double z1) {
    assert(z < zback);
    z0 = std::clamp(z0, z, zback);
    z1 = std::clamp(z1, z0, zback);
    if (z0 == z && z1 == zback) return {alpha, 1.0f};
    return split_volume(alpha, (z1 - z0) / (zback - z));
}

std::array<double, 3> volume_opacity_moments(double alpha) {
    return volume_opacity_moments(piece_opacity(alpha));
}

std::array<double, 3> volume_opacity_moments(const PieceOpacity& p) {
    const double alpha = p.alpha, tau = p.tau;
    if (!(alpha > 0.0)) return {1.0 / 2, 1.0 / 3, 1.0 / 4};
    if (alpha >= 1.0) return {0.0, 0.0, 0.0};
    // Density of s: tau e^(-tau s) / alpha, tau = optical depth. With I_k = int_0^1 s^k e^(-tau s)
    // ds, E[s^k] = I_k / I_0.
    std::array<double, 4> I{};
    if (tau <= 1.0) {
        // Series I_k = sum_n (-tau)^n / (n! (n + k + 1)): alternating with falling terms, no
        // cancellation; 20 terms leave < 1e-19 at tau = 1.
        double term = 1.0;  // (-tau)^n / n!
        for (int n = 0; n < 20; ++n) {
            for (int k = 0; k < 4; ++k) I[size_t(k)] += term / (n + k + 1);
            term *= -tau / (n + 1);
        }
    } else {
        // Integration by parts: I_0 = alpha / tau, I_k = (k I_(k-1) - e^(-tau)) / tau (each step
        // multiplies earlier rounding by k / tau < 3).
        const double e = 1.0 - alpha;
        I[0] = alpha / tau;
        for (int k = 1; k < 4; ++k) I[size_t(k)] = (k * I[size_t(k - 1)] - e) / tau;
    }
    return {I[1] / I[0], I[2] / I[0], I[3] / I[0]};
}

double volume_opacity_mean(double alpha) { return volume_opacity_mean(piece_opacity(alpha)); }

double volume_opacity_mean(const PieceOpacity& p) {
    const double alpha = p.alpha, tau = p.tau;
    if (!(alpha > 0.0)) return 0.5;
    if (alpha >= 1.0) return 0.0;
    // 1/tau - 1/expm1(tau) cancels for small tau: its series 1/2 - tau/12 + tau^3/720 - ...
    // (Bernoulli numbers) leaves < 1e-13 below 0.25.
    if (tau < 0.25) {
        const double t2 = tau * tau;
        return 0.5 - tau * (1.0 / 12 - t2 * (1.0 / 720 - t2 * (1.0 / 30240 - t2 / 1209600)));
    }
    return 1.0 / tau - (1.0 - alpha) / alpha;  // 1 / (e^tau - 1), tau >= 0.25: no cancellation
}

CoincidentMerge merge_coincident(float a1f, float a2f) {
    double a1 = clamp01(a1f), a2 = clamp01(a2f);
    CoincidentMerge m;
    double am = a1 + a2 - a1 * a2;
    m.alpha = float(am);
    if (a1 == 1.0 && a2 == 1.0) {
        m.w1 = m.w2 = 0.5f;
    } else if (a1 == 1.0) {
        m.w1 = 1.0f;
    } else if (a2 == 1.0) {
        m.w2 = 1.0f;
    } else {
        double u1 = a1 > 0 ? -std::log1p(-a1) : 0.0;
        double u2 = a2 > 0 ? -std::log1p(-a2) : 0.0;
        double v1 = a1 > 0 ? u1 / a1 : 1.0;
        double v2 = a2 > 0 ? u2 / a2 : 1.0;
        double u = u1 + u2;
        double w = u != 0.0 ? am / u : 1.0;
        m.w1 = float(v1 * w);
        m.w2 = float(v2 * w);
    }
    return m;
}

float merge_coincident_weights(std::span<const float> alphas, std::span<float> weights) {
    assert(weights.size() >= alphas.size());
    size_t n = alphas.size();
    size_t opaque = 0;
    for (float a : alphas) opaque += clamp01(a) == 1.0f;
    if (opaque > 0) {
        float share = 1.0f / float(opaque);
        for (size_t k = 0; k < n; ++k) weights[k] = clamp01(alphas[k]) == 1.0f ? share : 0.0f;
        return 1.0f;
    }
    // u = -log(1 - a) is additive over coincident samples, and colour * u / a is too.
    double u_sum = 0.0;
    for (size_t k = 0; k < n; ++k) {
        double a = clamp01(alphas[k]);
        u_sum += a > 0 ? -std::log1p(-a) : 0.0;
    }
    double am = -std::expm1(-u_sum);
    double w = u_sum != 0.0 ? am / u_sum : 1.0;
    for (size_t k = 0; k < n; ++k) {
        double a = clamp01(alphas[k]);
        double v = a > 0 ? -std::log1p(-a) / a : 1.0;
        weights[k] = float(v * w);
    }
    return float(am);
}

bool pixel_is_tidy(const DeepRows& rows, size_t pixel) { return depths_tidy(depths_of(rows, pixel)); }

bool pixel_is_tidy(const DeepRows& rows, const SampleChannels& roles, size_t pixel) {
    return depths_tidy(depths_of(rows, roles.z, roles.zback, pixel));
}

bool sort_pixel_samples(DeepRows& rows, size_t pixel, PixelScratch& s) {
    PixelDepths d = depths_of(rows, pixel);
    if (d.n < 2) return false;
    bool sorted = true;
    for (uint32_t i = 1; i < d.n && sorted; ++i) sorted = !d.less(i, i - 1);
    if (sorted) return false;
    s.order.resize(d.n);
    std::iota(s.order.begin(), s.order.end(), 0u);
    std::stable_sort(s.order.begin(), s.order.end(),
                     [&](uint32_t a, uint32_t b) { return d.less(a, b); });
    for (auto& c : rows.channels) {
        if (c.is_uint()) {
            uint32_t* v = c.ids.data() + d.first;
            s.tmp_u.assign(v, v + d.n);
            for (uint32_t i = 0; i < d.n; ++i) v[i] = s.tmp_u[s.order[i]];
        } else {
            float* v = c.values.data() + d.first;
            s.tmp_f.assign(v, v + d.n);
            for (uint32_t i = 0; i < d.n; ++i) v[i] = s.tmp_f[s.order[i]];
        }
    }
    return true;
}

uint64_t sort_samples(DeepRows& rows, int threads) {
    if (rows.z_channel() < 0) throw Error("deep image", "sorting samples needs a Z channel");
    std::atomic<uint64_t> needed{0};
    int w = rows.region.width();
    parallel_rows(rows.region.y0, rows.region.y1, threads, [&](int y) {
        thread_local PixelScratch scratch;
        uint64_t count = 0;
        size_t p0 = size_t(y - rows.region.y0) * size_t(w);
        for (size_t p = p0; p < p0 + size_t(w); ++p) count += sort_pixel_samples(rows, p, scratch);
        needed += count;
    });
    rows.sorted = true;
    return needed;
}

namespace {

// The samples of one pixel with their channel roles: what the steps of tidy_pixel read.
struct PixelSamples {
    const DeepRows& rows;
    const SampleChannels& roles;
    PixelDepths d;
    const float* alpha;
    float colour(size_t k, uint32_t i) const {
        return rows.channels[size_t(roles.colour[k])].values[d.first + i];
    }
    uint32_t id(size_t k, uint32_t i) const {
        return rows.channels[size_t(roles.ids[k])].ids[d.first + i];
    }
};

void clear_samples(TidyPixel& out) {
    out.z.clear();
    out.zback.clear();
    out.alpha.clear();
    out.colour.clear();
    out.ids.clear();
}

// A pixel that is tidy already: its samples as they are.
void copy_samples(const PixelSamples& px, TidyPixel& out) {
    const size_t nc = px.roles.colour.size(), nu = px.roles.ids.size();
    for (uint32_t i = 0; i < px.d.n; ++i) {
        out.z.push_back(px.d.front(i));
        out.zback.push_back(px.d.back(i));
        out.alpha.push_back(px.alpha[i]);
        for (size_t k = 0; k < nc; ++k) out.colour.push_back(px.colour(k, i));
        for (size_t k = 0; k < nu; ++k) out.ids.push_back(px.id(k, i));
    }
}

// 1. Every depth at which some volume may have to be split: all fronts, all volume backs.
void collect_cuts(const PixelDepths& d, PixelScratch& s) {
    s.cuts.clear();
    for (uint32_t i = 0; i < d.n; ++i) {
        if (std::isnan(d.front(i))) continue;  // no position: dropped
        s.cuts.push_back(d.front(i));
        if (d.back(i) > d.front(i)) s.cuts.push_back(d.back(i));
    }
    std::sort(s.cuts.begin(), s.cuts.end());
    s.cuts.erase(std::unique(s.cuts.begin(), s.cuts.end()), s.cuts.end());
}

// 2. Split each volume at the cuts strictly inside it; points stay whole. Samples are visited in
// (Z, ZBack) order so that merged pieces keep the ids of the front-most sample.
void cut_into_pieces(const PixelSamples& px, PixelScratch& s) {
    const PixelDepths& d = px.d;
    s.order.resize(d.n);
    std::iota(s.order.begin(), s.order.end(), 0u);
    std::stable_sort(s.order.begin(), s.order.end(),
                     [&](uint32_t a, uint32_t b) { return d.less(a, b); });
    s.pieces.clear();
    for (uint32_t i : s.order) {
        double z = d.front(i), zb = d.back(i);
        if (std::isnan(z)) continue;
        if (!(zb > z)) {
            s.pieces.push_back({z, z, i, px.alpha[i], 1.0f});
            continue;
        }
        auto k = size_t(std::lower_bound(s.cuts.begin(), s.cuts.end(), z) - s.cuts.begin());
        for (; k + 1 < s.cuts.size() && s.cuts[k] < zb; ++k) {
            SamplePiece piece = cut_volume(px.alpha[i], z, zb, s.cuts[k], s.cuts[k + 1]);
            s.pieces.push_back({s.cuts[k], s.cuts[k + 1], i, piece.alpha, piece.colour_scale});
        }
    }
}

// 4. One output sample of the coincident pieces [r0, r1) (same [z0, z1)).
void merge_run(const PixelSamples& px, PixelScratch& s, size_t r0, size_t r1, TidyPixel& out) {
    const size_t nc = px.roles.colour.size(), nu = px.roles.ids.size();
    const auto& head = s.pieces[r0];
    out.z.push_back(float(head.z0));
    out.zback.push_back(float(head.z1));
    if (r1 - r0 == 1) {
        out.alpha.push_back(head.alpha);
        for (size_t k = 0; k < nc; ++k)
            out.colour.push_back(head.colour_scale * px.colour(k, head.src));
    } else {
        size_t m = r1 - r0;
        s.alphas.resize(m);
        s.weights.resize(m);
        for (size_t j = 0; j < m; ++j) s.alphas[j] = s.pieces[r0 + j].alpha;
        out.alpha.push_back(merge_coincident_weights(s.alphas, s.weights));
        for (size_t k = 0; k < nc; ++k) {
            double c = 0.0;
            for (size_t j = 0; j < m; ++j) {
                const auto& pc = s.pieces[r0 + j];
                c += double(s.weights[j]) * pc.colour_scale * px.colour(k, pc.src);
            }
            out.colour.push_back(float(c));
        }
    }
    for (size_t k = 0; k < nu; ++k) out.ids.push_back(px.id(k, head.src));
}

// 3. Sort the pieces by (front, back), 4. merge coincident runs.
void merge_pieces(const PixelSamples& px, PixelScratch& s, TidyPixel& out) {
    std::stable_sort(s.pieces.begin(), s.pieces.end(), [](const auto& a, const auto& b) {
        return a.z0 != b.z0 ? a.z0 < b.z0 : a.z1 < b.z1;
    });
    for (size_t r0 = 0; r0 < s.pieces.size();) {
        size_t r1 = r0 + 1;
        while (r1 < s.pieces.size() && s.pieces[r1].z0 == s.pieces[r0].z0 &&
               s.pieces[r1].z1 == s.pieces[r0].z1)
            ++r1;
        merge_run(px, s, r0, r1, out);
        r0 = r1;
    }
}

}  // namespace

void tidy_pixel(const DeepRows& rows, const SampleChannels& roles, size_t pixel, PixelScratch& s,
                TidyPixel& out) {
    const PixelDepths d = depths_of(rows, roles.z, roles.zback, pixel);
    const PixelSamples px{rows, roles, d,
                          rows.channels[size_t(roles.alpha)].values.data() + d.first};
    clear_samples(out);
    if (depths_tidy(d)) return copy_samples(px, out);
    collect_cuts(d, s);
    cut_into_pieces(px, s);
    merge_pieces(px, s, out);
}

namespace {

// One row of a make_tidy result, before the rows are put together.
struct TidyRow {
    std::vector<uint32_t> counts;  // samples per pixel
    TidyPixel samples;             // all the row's samples, concatenated
};

// Pass 1: tidy each row into its own buffers (rows are independent).
std::vector<TidyRow> tidy_rows(const DeepRows& rows, const SampleChannels& roles, int threads) {
    const int w = rows.region.width();
    std::vector<TidyRow> out_rows(static_cast<size_t>(rows.region.height()));
    parallel_rows(rows.region.y0, rows.region.y1, threads, [&](int y) {
        thread_local PixelScratch scratch;
        thread_local TidyPixel px;
        TidyRow& ro = out_rows[size_t(y - rows.region.y0)];
        ro.counts.resize(size_t(w));
        size_t p0 = size_t(y - rows.region.y0) * size_t(w);
        for (size_t x = 0; x < size_t(w); ++x) {
            tidy_pixel(rows, roles, p0 + x, scratch, px);
            ro.counts[x] = uint32_t(px.size());
            auto append = [](auto& dst, const auto& src) { dst.insert(dst.end(), src.begin(), src.end()); };
            append(ro.samples.z, px.z);
            append(ro.samples.zback, px.zback);
            append(ro.samples.alpha, px.alpha);
            append(ro.samples.colour, px.colour);
            append(ro.samples.ids, px.ids);
        }
    });
    return out_rows;
}

// Pass 2, first half: the result's offsets and channels (allocated); row_start[r] is the first
// sample of row r.
DeepRows allocate_tidy(const DeepRows& rows, const std::vector<TidyRow>& out_rows,
                       std::vector<uint64_t>& row_start) {
    const int h = rows.region.height();
    DeepRows result;
    result.region = rows.region;
    result.sorted = true;
    result.offsets.assign(rows.region.area() + 1, 0);
    row_start.assign(size_t(h) + 1, 0);
    size_t p = 0;
    for (int r = 0; r < h; ++r) {
        row_start[size_t(r)] = result.offsets[p];
        for (uint32_t c : out_rows[size_t(r)].counts) {
            result.offsets[p + 1] = result.offsets[p] + c;
            ++p;
        }
    }
    row_start[size_t(h)] = result.offsets.back();
    const uint64_t total = result.offsets.back();
    for (const auto& c : rows.channels) {
        DeepChannel dc{c.spec, {}, {}};
        // Zeroed: make_tidy writes the colour channels and the first Z, ZBack and A, so a
        // second channel of one of those names (a multi-view file's renamed pair) keeps zeros.
        if (c.is_uint())
            dc.ids.resize(total);
        else
            dc.values.assign(total, 0.0f);
        result.channels.push_back(std::move(dc));
    }
    return result;
}

}  // namespace

DeepRows make_tidy(const DeepRows& rows, int threads) {
    require_z_and_a(rows, "making samples tidy");
    const SampleChannels roles(rows);
    const std::vector<int>& colour_idx = roles.colour;
    const std::vector<int>& uint_idx = roles.ids;
    const size_t nc = colour_idx.size(), nu = uint_idx.size();
    const std::vector<TidyRow> out_rows = tidy_rows(rows, roles, threads);

    // Pass 2: offsets, then copy rows into place in parallel.
    std::vector<uint64_t> row_start;
    DeepRows result = allocate_tidy(rows, out_rows, row_start);
    const int zc = rows.z_channel(), zbc = rows.zback_channel(), ac = rows.alpha_channel();
    parallel_rows(0, rows.region.height(), threads, [&](int r) {
        const TidyPixel& src = out_rows[size_t(r)].samples;
        const uint64_t s0 = row_start[size_t(r)];
        const size_t n = src.size();
        std::copy(src.z.begin(), src.z.end(), result.channels[size_t(zc)].values.begin() + s0);
        std::copy(src.alpha.begin(), src.alpha.end(),
                  result.channels[size_t(ac)].values.begin() + s0);
        if (zbc >= 0)
            std::copy(src.zback.begin(), src.zback.end(),
                      result.channels[size_t(zbc)].values.begin() + s0);
        for (size_t k = 0; k < nc; ++k) {
            float* dst = result.channels[size_t(colour_idx[k])].values.data() + s0;
            for (size_t i = 0; i < n; ++i) dst[i] = src.colour[i * nc + k];
        }
        for (size_t k = 0; k < nu; ++k) {
            uint32_t* dst = result.channels[size_t(uint_idx[k])].ids.data() + s0;
            for (size_t i = 0; i < n; ++i) dst[i] = src.ids[i * nu + k];
        }
    });
    return result;
}

bool is_tidy(const DeepRows& rows) {
    if (rows.z_channel() < 0) return false;
    const SampleChannels roles(rows);
    for (size_t p = 0; p < rows.region.area(); ++p)
        if (!pixel_is_tidy(rows, roles, p)) return false;
    return true;
}

}  // namespace multirig
