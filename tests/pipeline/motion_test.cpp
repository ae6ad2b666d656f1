// Motion (design.md 3.6, 7; issue 9): a sphere moving in depth through the blend over 24 frames
// must move smoothly in each eye of the composite. With `resample: nearest` each rig's image is
// shifted by whole columns inside the blend, so the track steps where floor(0.5 + delta) changes;
// with `linear` the shift is continuous and the track smooth.
//
// Oracle: the analytic image position of the sphere's centre in the composite of eye e,
// x^e(z) = sum_k w_k(z) (x_k^e(z) - delta_k^e(z)) (x_k^e: rig k's projection; the cast ray of
// column x^e - delta passes through the centre at depth z, design.md 3.1), which a perfect
// composite follows whatever the ray shape. The residual track r(t) = centroid(t) - x^e(z(t))
// (t = frame) holds what the composite adds (and the renders' small, slowly varying centroid
// bias); the test fits a cubic to r by least squares and bounds its largest deviation from the
// fit: 0.05 px with linear (the issue's bound). Nearest's is printed (it steps).
//
// Sampling noise of the renders (what the bound must sit well below): the same residual of rig
// 0's own straight render (its flatten; x_0^e is the oracle there), asserted <= 0.01 px.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "multirig/blend/blend_geometry.h"
#include "multirig/deep/flatten.h"
#include "multirig/pipeline/compositor.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/deep_renderer.h"
#include "multirig/render/scene_file.h"
#include "support/image_measures.h"

namespace multirig {
namespace {

constexpr int kFrames = 24;
// Camera 512x215 (f = 450 px), rows [cy - 20, cy + 20): the sphere (radius 0.5) is 12.5 to 3.6 px
// in radius over z 18-62 (frames 0-23: into the blend at frame 1, out of it at frame 22), centred
// 40 px right of the principal point on the middle row. 144 rays per pixel on a regular 12x12 grid
// (no jitter): the straight render's residual is then 0.005 px from a cubic (64 rays: 0.008,
// 256: 0.006; centred on the axis: 0.012 at 64), ten times below the bound.
constexpr int kWidth = 512, kHeight = 215, kHalfRows = 20;
constexpr double kRadius = 0.5, kOffsetPx = 40, kZ0 = 18, kZ1 = 62;

double frame_depth(int t) { return kZ0 + (kZ1 - kZ0) * t / (kFrames - 1); }

// Largest |r(t) - c(t)| over the frames, c the least-squares cubic in t (t scaled to [-1, 1]; 4x4
// normal equations solved by Gaussian elimination with partial pivoting).
double cubic_fit_deviation(const std::vector<double>& r) {
    const size_t n = r.size();
    double m[4][5] = {};
    auto u_of = [&](size_t t) { return 2.0 * double(t) / double(n - 1) - 1.0; };
    for (size_t t = 0; t < n; ++t) {
        double p[4] = {1, u_of(t), 0, 0};
        p[2] = p[1] * p[1];
        p[3] = p[2] * p[1];
        for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 4; ++j) m[i][j] += p[i] * p[j];
            m[i][4] += p[i] * r[t];
        }
    }
    for (int c = 0; c < 4; ++c) {
        int piv = c;
        for (int i = c + 1; i < 4; ++i)
            if (std::abs(m[i][c]) > std::abs(m[piv][c])) piv = i;
        std::swap(m[c], m[piv]);
        for (int i = 0; i < 4; ++i) {
            if (i == c) continue;
            const double f = m[i][c] / m[c][c];
            for (int j = c; j < 5; ++j) m[i][j] -= f * m[c][j];
        }
    }
    double worst = 0;
    for (size_t t = 0; t < n; ++t) {
        const double u = u_of(t);
        const double fit = m[0][4] / m[0][0] + m[1][4] / m[1][1] * u + m[2][4] / m[2][2] * u * u +
                           m[3][4] / m[3][3] * u * u * u;
        worst = std::max(worst, std::abs(r[t] - fit));
    }
    return worst;
}

struct Frame {
    double z = 0, X = 0;
    std::vector<std::array<DeepRows, 2>> renders{2};
    std::vector<std::array<const DeepRows*, 2>> inputs{2};
};

Frame render_frame(const RigSet& rs, int t, Bounds band) {
    Frame f;
    f.z = frame_depth(t);
    f.X = kOffsetPx * f.z / rs.camera.focal_px;
    char text[256];
    std::snprintf(text, sizeof text,
                  R"({"objects": [{"type": "sphere", "center": [%.17g, 0, %.17g],
                        "radius": %.17g, "color": [0.9, 0.8, 0.7]}]})",
                  f.X, f.z, kRadius);
    const Scene scene = parse_scene_text(text, "test:");
    RenderOptions ro;
    ro.spp = 144;
    ro.jitter = false;
    ro.threads = 1;
    for (int k = 0; k < 2; ++k)
        for (int e = 0; e < 2; ++e) {
            f.renders[size_t(k)][size_t(e)] =
                render_deep(scene, rs.camera, rs.rigs[size_t(k)], eye_at(e), band, ro);
            f.inputs[size_t(k)][size_t(e)] = &f.renders[size_t(k)][size_t(e)];
        }
    return f;
}

// The composite's analytic image position of the centre (X, z) in eye e (see the top).
double expected_x(const RigSet& rs, const BlendGeometry& g, Eye e, double X, double z) {
    double x = 0;
    for (int k = 0; k < 2; ++k)
        x += g.weight(k, z) * (rs.rigs[size_t(k)].project(rs.camera, e, X, z) - g.delta(k, e, z));
    return x;
}

TEST(Motion, SphereMovingInDepthThroughTheBlendTracksSmoothly) {
    const RigSet rs = scale_rig_set(builtin_rigs("castle"), kWidth, kHeight);
    const int yc = int(rs.camera.cy);
    const Bounds band{0, yc - kHalfRows, kWidth, yc + kHalfRows};
    std::vector<Frame> frames;
    for (int t = 0; t < kFrames; ++t) frames.push_back(render_frame(rs, t, band));

    // The renders' own noise: rig 0's straight image against its projection.
    for (int e = 0; e < 2; ++e) {
        std::vector<double> r;
        for (const Frame& f : frames)
            r.push_back(test::alpha_centroid_x(
                            flatten(f.renders[0][size_t(e)], {0, 0, kWidth, kHeight}, nullptr, 1)) -
                        rs.rigs[0].project(rs.camera, eye_at(e), f.X, f.z));
        const double dev = cubic_fit_deviation(r);
        std::printf("straight render (rig %s), %s eye: largest deviation from a cubic %.4f px\n",
                    rs.rigs[0].name.c_str(), to_string(eye_at(e)), dev);
        EXPECT_LE(dev, 0.01) << to_string(eye_at(e));
    }

    for (RayShape shape : {RayShape::Bezier, RayShape::Linear})
        for (Resample resample : {Resample::Linear, Resample::Nearest}) {
            BlendSettings b;
            b.start = kBuiltinBlendZa;
            b.end = kBuiltinBlendZb;
            b.shape = shape;
            b.resample = resample;
            CompositorOptions co;
            co.threads = 1;
            const Compositor comp(rs.camera, rs.rigs, {b}, co);
            std::array<std::vector<double>, 2> r;
            for (const Frame& f : frames) {
                std::array<Compositor::EyeRows, 2> out;
                CompositeStats stats;
                comp.composite_rows(f.inputs, band.y0, band.y1, out, stats);
                for (int e = 0; e < 2; ++e)
                    r[size_t(e)].push_back(test::alpha_centroid_x(out[size_t(e)].flat) -
                                           expected_x(rs, comp.geometry(0), eye_at(e), f.X, f.z));
            }
            for (int e = 0; e < 2; ++e) {
                const double dev = cubic_fit_deviation(r[size_t(e)]);
                const std::string key = std::string(to_string(shape)) + "_" + to_string(resample) +
                                        "_" + to_string(eye_at(e));
                std::printf("%-24s largest deviation of the track from a cubic: %.4f px\n",
                            key.c_str(), dev);
                RecordProperty(key, std::to_string(dev));
                if (resample == Resample::Linear) {
                    EXPECT_LE(dev, 0.05) << key;
                }
            }
        }
}

}  // namespace
}  // namespace multirig
