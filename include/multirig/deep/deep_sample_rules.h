// Deep sample rules of OpenEXR's "Interpreting OpenEXR Deep Pixels": splitting a volume sample,
// merging coincident samples, sorting, making a pixel tidy.
//
// Definitions (the document's):
// - A sample with Z < ZBack is a volume sample covering the half-open depth range [Z, ZBack);
//   otherwise it is a point sample at Z (its alpha and colour are step functions of depth).
//   Without a ZBack channel every sample is a point sample.
// - Sorted: within a pixel, samples ordered by (Z, ZBack) ascending.
// - Tidy: sorted and non-overlapping: no sample's Z lies strictly inside a volume sample, no two
//   volume samples partly overlap, no two samples are coincident (same Z and same
//   max(Z, ZBack)). A point sample at a volume's front is fine (the point comes first).
// - Colour channels (every float/half channel other than Z, ZBack, A) are premultiplied by A.
//
// The scalar functions are pure, allocate nothing and are safe to call from any thread; they are
// meant for hot loops. The DeepRows functions parallelise over rows (parallel_rows) and their
// results do not depend on the thread count.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "multirig/deep/deep_rows.h"

namespace multirig {

// ---- one volume sample ---------------------------------------------------------------------

/// Alpha of the fraction `fraction` (in [0, 1]) of a volume sample's thickness:
/// 1 - (1 - alpha)^fraction, computed as -expm1(fraction * log1p(-alpha)) so that tiny alphas
/// keep their precision. alpha is clamped to [0, 1]; alpha == 1 gives 1 for any fraction > 0.
float split_alpha(float alpha, double fraction);

/// Factor that scales the colour of a volume sample to the piece of thickness `fraction`:
/// split_alpha(alpha, fraction) / alpha, or `fraction` when alpha is 0 (the limit), 1 when
/// alpha == 1 (an opaque sample's every piece has the whole colour, as in the document's code).
float split_colour_scale(float alpha, double fraction);

/// Alpha and colour factor of one piece of a sample.
struct SamplePiece {
    float alpha = 0.0f;
    float colour_scale = 0.0f;  ///< multiply every colour channel of the sample by this
};

/// split_alpha and split_colour_scale of the same fraction at once, with the bits of each: the
/// compositor's hot path (one log1p and one expm1 per piece instead of two of each).
SamplePiece split_volume(float alpha, double fraction);

/// A volume sample's opacity as its optical depth tau = -log(1 - alpha) (alpha clamped to [0, 1];
/// +inf at 1): computed once per sample, it makes every piece's split and weight free of
/// logarithms (the blend compositing's hot path, issue 10).
double optical_depth(float alpha);

/// A piece's opacity in double, with its optical depth (volume_opacity_mean's argument).
struct PieceOpacity {
    double alpha = 0.0;
    double tau = 0.0;  ///< -log(1 - alpha); +inf when alpha == 1
};
/// The opacity `alpha` with its optical depth (0 for alpha <= 0, +inf for alpha >= 1; alpha is
/// kept as given).
PieceOpacity piece_opacity(double alpha);

/// split_volume from the sample's optical_depth(alpha) `tau` (one expm1): alpha' =
/// 1 - e^(-fraction tau), the same rule, and the piece's opacity for its weight.
SamplePiece split_volume(float alpha, double tau, double fraction, PieceOpacity& piece);

/// split_volume(alpha, tau, fraction, piece) in three steps, for a caller that splits several
/// pieces at once: their expm1 calls, issued one after another, then overlap (each is a long
/// chain of dependent operations). plan_split tells whether the split takes expm1 of the
/// piece's optical depth `exponent`; split_exponential(plan) is then the piece's alpha (else 0,
/// which finish_split ignores), which finish_split takes as `e`.
struct SplitPlan {
    double fraction = 0.0;
    double exponent = 0.0;
    bool exponential = false;
};
SplitPlan plan_split(float alpha, double tau, double fraction);
inline double split_exponential(const SplitPlan& plan) {
    return plan.exponential ? -std::expm1(-plan.exponent) : 0.0;
}
SamplePiece finish_split(float alpha, double tau, const SplitPlan& plan, double e,
                         PieceOpacity& piece);

/// The piece [z0, z1) of the volume sample [z, zback) with alpha `alpha`. Requires
/// z <= z0 <= z1 <= zback and z < zback (asserted); depths are clamped into [z, zback).
SamplePiece cut_volume(float alpha, double z, double zback, double z0, double z1);

/// Where a volume sample's opacity lies along its depth (the medium is homogeneous, which is
/// what the split rule above says): the moments E[s], E[s^2], E[s^3] of the normalised depth
/// s = (z - Z) / (ZBack - Z) in [0, 1] under d alpha(s) / alpha, alpha(s) = 1 - (1 - alpha)^s.
/// So a quantity linear (cubic) in depth, averaged over the sample's opacity, is a combination
/// of these. alpha <= 0: uniform (1/2, 1/3, 1/4; colour without opacity spreads with thickness,
/// as split_colour_scale); alpha >= 1: all at the front (0, 0, 0). Relative error < 1e-14.
std::array<double, 3> volume_opacity_moments(double alpha);
/// E[s] alone, as volume_opacity_moments(alpha)[0] but cheaper (one log1p and one expm1 or a
/// short series: 1/tau - 1/(e^tau - 1)), for weights linear in depth.
double volume_opacity_mean(double alpha);
/// The same two from a piece's opacity and optical depth (no logarithm; no exponential either:
/// e^tau - 1 = alpha / (1 - alpha)).
std::array<double, 3> volume_opacity_moments(const PieceOpacity& p);
double volume_opacity_mean(const PieceOpacity& p);

// ---- two coincident samples ----------------------------------------------------------------

/// Merging two coincident samples (two volume samples with the same [Z, ZBack), or two point
/// samples at the same Z) into one. The merged colour is linear in the inputs' colours, so it is
/// returned as two weights: c = w1 * c1 + w2 * c2 for every colour channel.
///   alpha = 1 - (1-a1)(1-a2) (computed as a1 + a2 - a1*a2);
///   both opaque: w1 = w2 = 1/2; one opaque: that one's colour (weights 1 and 0);
///   otherwise u_k = -log1p(-a_k), v_k = u_k / a_k (1 when a_k == 0), w = alpha / (u1 + u2)
///   (1 when u1 + u2 == 0), w1 = v1 * w, w2 = v2 * w.
/// Alphas are clamped to [0, 1] first. The formula does not depend on depth.
struct CoincidentMerge {
    float alpha = 0.0f;
    float w1 = 0.0f;
    float w2 = 0.0f;
};
CoincidentMerge merge_coincident(float a1, float a2);

/// The same for n >= 1 coincident samples at once, order-independent: alpha = 1 - prod(1-a_k);
/// if some are opaque, the colour is the mean of the opaque ones' colours; otherwise
/// w_k = v_k * alpha / sum(u). For n == 2 it equals merge_coincident. Writes n weights into
/// `weights` (size >= n) and returns the merged alpha.
float merge_coincident_weights(std::span<const float> alphas, std::span<float> weights);

// ---- pixels of a DeepRows ------------------------------------------------------------------

/// The roles of a DeepRows' channels, looked up once (by name) so per-pixel code does not.
struct SampleChannels {
    int z = -1, zback = -1, alpha = -1;  ///< -1 when absent
    std::vector<int> colour;             ///< DeepRows::colour_channels()
    std::vector<int> ids;                ///< uint channels, in channel order
    SampleChannels() = default;
    explicit SampleChannels(const DeepRows& rows);
};

/// True when the pixel is sorted and non-overlapping (see the definition above).
bool pixel_is_tidy(const DeepRows& rows, size_t pixel);
bool pixel_is_tidy(const DeepRows& rows, const SampleChannels& roles, size_t pixel);

/// Reusable per-thread buffers for sorting and tidying pixels (so that hot loops do not
/// allocate). One per thread; not shared.
struct PixelScratch {
    std::vector<uint32_t> order;
    std::vector<float> tmp_f;
    std::vector<uint32_t> tmp_u;
    // make_tidy working sets
    std::vector<double> cuts;
    struct Piece {
        double z0, z1;
        uint32_t src;  ///< sample index inside the pixel
        float alpha;
        float colour_scale;
    };
    std::vector<Piece> pieces;
    std::vector<float> alphas, weights;
};

/// Stable-sorts the samples of one pixel by (Z, ZBack) in place (all channels move together).
/// Returns true when the pixel was not already sorted. NaN depths sort last.
bool sort_pixel_samples(DeepRows& rows, size_t pixel, PixelScratch& scratch);

/// Sorts every pixel (parallel over rows); sets rows.sorted. Returns how many pixels needed it.
/// This is the one sorting function of the project: readers call it when the file's
/// deepImageState is not SORTED/TIDY, merge_passes calls it on the merged samples.
uint64_t sort_samples(DeepRows& rows, int threads = 0);

/// One tidy pixel, as structure of arrays over its samples, for code that composites or
/// writes tidy samples without going through a DeepRows.
struct TidyPixel {
    std::vector<float> z, zback, alpha;
    /// colour[i * C + k]: colour channel k (in rows.colour_channels() order) of sample i.
    std::vector<float> colour;
    /// ids[i * U + k]: uint channel k (in channel order) of sample i (of the merge's first
    /// sample in depth order when samples were merged).
    std::vector<uint32_t> ids;
    size_t size() const { return alpha.size(); }
};

/// Makes one pixel tidy following the document: volume samples are split at every other
/// sample's Z and every other volume's ZBack that lies strictly inside them, then coincident
/// samples (same [Z, ZBack), or points at the same Z) are merged with merge_coincident_weights,
/// then the result is sorted. Point samples keep ZBack = Z. Requires Z and A channels (missing
/// ZBack: all point samples). The result replaces `out`'s contents (its capacity is reused).
void tidy_pixel(const DeepRows& rows, const SampleChannels& roles, size_t pixel,
                PixelScratch& scratch, TidyPixel& out);

/// The tidy form of a whole block (same region and channels; a ZBack channel is kept when the
/// input has one). Parallel over rows. Requires Z and A channels (throws Error otherwise).
DeepRows make_tidy(const DeepRows& rows, int threads = 0);

/// True when every pixel is tidy.
bool is_tidy(const DeepRows& rows);

}  // namespace multirig
