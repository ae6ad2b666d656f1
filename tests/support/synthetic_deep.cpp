#include "support/synthetic_deep.h"

#include <algorithm>
#include <cassert>
#include <sstream>

namespace multirig::test {

std::string SyntheticScene::to_string() const {
    std::ostringstream s;
    s << camera.to_string();
    for (const Rig& r : rigs) s << " " << r.to_string();
    for (const BlendSettings& b : blends) s << " " << b.to_string();
    return s.str();
}

SyntheticScene random_scene(std::mt19937_64& rng, int width, int height, int rig_count,
                            AlphaMode alpha) {
    std::uniform_real_distribution<double> U(0.0, 1.0);
    auto uni = [&](double a, double b) { return a + (b - a) * U(rng); };
    for (int attempt = 0; attempt < 1000; ++attempt) {
        SyntheticScene sc;
        const int W = width > 0 ? width : 16 + int(rng() % 81);
        sc.camera.width = W;
        sc.camera.height = height;
        sc.camera.focal_px = W * uni(0.6, 1.6);
        sc.camera.cx = W / 2.0 + uni(-2, 2);
        sc.camera.cy = height / 2.0;
        double b = uni(0.05, 0.4), zc = uni(4, 15), z = uni(5, 20);
        for (int k = 0; k < rig_count; ++k) {
            Rig r;
            r.name = "rig" + std::to_string(k + 1);
            r.interaxial = b;
            r.hit_px = sc.camera.focal_px * b / zc;
            sc.rigs.push_back(r);
            if (k + 1 < rig_count) {
                BlendSettings bl;
                bl.start = z;
                bl.end = z + uni(3, 40);
                const int shape = int(rng() % 3);
                bl.shape = shape == 0 ? RayShape::Linear
                                      : shape == 1 ? RayShape::Bezier : RayShape::Hard;
                bl.tension = uni(0.1, 1.0);
                bl.ratio = uni(0.3, 3.0);
                bl.weights = rng() % 2 ? WeightCurve::Linear : WeightCurve::Smooth;
                bl.alpha = alpha;
                sc.blends.push_back(bl);
                z = bl.end + uni(0, 10);
                b *= uni(1.0, 4.0);
                zc *= uni(1.0, 3.0);
            }
        }
        try {
            if (validate_blends(sc.camera, sc.rigs, sc.blends, false, "").empty()) return sc;
        } catch (const std::exception&) {
        }
    }
    assert(false && "no consistent scene found");
    return {};
}

DeepRows make_deep_rows(Bounds region, const std::vector<std::string>& colours, bool with_zback,
                        const std::function<void(int, int, std::vector<SyntheticSample>&)>& fill) {
    std::vector<ChannelSpec> specs;
    for (const std::string& c : colours) specs.push_back({c, SampleType::Float});
    const int a = int(specs.size());
    specs.push_back({"A", SampleType::Float});
    specs.push_back({"Z", SampleType::Float});
    if (with_zback) specs.push_back({"ZBack", SampleType::Float});
    DeepRowsBuilder b(region, specs);
    std::vector<SyntheticSample> px;
    for (int y = region.y0; y < region.y1; ++y)
        for (int x = region.x0; x < region.x1; ++x) {
            px.clear();
            fill(x, y, px);
            std::stable_sort(px.begin(), px.end(), [&](const auto& p, const auto& q) {
                const float pb = with_zback ? p.zback : p.z, qb = with_zback ? q.zback : q.z;
                return p.z != q.z ? p.z < q.z : pb < qb;
            });
            for (const SyntheticSample& s : px) {
                const size_t i = b.add_sample();
                for (size_t c = 0; c < colours.size(); ++c)
                    b.set(int(c), i, c < s.colour.size() ? s.colour[c] : 0.0f);
                b.set(a, i, s.alpha);
                b.set(a + 1, i, s.z);
                if (with_zback) b.set(a + 2, i, std::max(s.zback, s.z));
            }
            b.end_pixel();
        }
    DeepRows rows = std::move(b).finish();
    rows.sorted = true;
    return rows;
}

DeepRows random_deep_rows(std::mt19937_64& rng, const RandomDeepOptions& o) {
    std::uniform_real_distribution<double> U(0.0, 1.0);
    auto uni = [&](double a, double b) { return a + (b - a) * U(rng); };
    std::poisson_distribution<int> count(o.mean_samples);
    const size_t nc = o.colours.size();
    return make_deep_rows(o.region, o.colours, o.with_zback, [&](int x, int, auto& px) {
        if (x < o.data_x0 || x >= o.data_x1) return;
        const int n = count(rng);
        double cursor = o.z_min;  // tidy: samples laid out front to back without overlap
        for (int k = 0; k < n; ++k) {
            SyntheticSample s;
            const bool special = !o.special_depths.empty() && U(rng) < 0.1;
            s.z = float(special ? o.special_depths[rng() % o.special_depths.size()]
                                : uni(o.z_min, o.z_max));
            if (o.tidy) {
                if (cursor >= o.z_max) break;
                s.z = float(uni(cursor, std::min(o.z_max, cursor + 2 * (o.z_max - o.z_min) / (n + 1))));
                if (special && o.special_depths[0] > cursor) s.z = float(o.special_depths[0]);
            }
            s.zback = s.z;
            if (o.with_zback && U(rng) < o.volume_fraction) {
                s.zback = float(s.z + uni(0.01, o.max_thickness));
                if (o.tidy && !o.special_depths.empty() && U(rng) < 0.2) {
                    // a volume straddling a special depth
                    const double sd = o.special_depths[rng() % o.special_depths.size()];
                    if (sd > cursor + 0.5) {
                        s.z = float(sd - uni(0.01, 0.5));
                        s.zback = float(sd + uni(0.01, 2.0));
                    }
                }
            }
            if (o.tidy) {
                if (!(s.z >= cursor)) continue;
                cursor = std::nextafter(std::max(double(s.zback), double(s.z)), 1e30);
            }
            const double r = U(rng);
            s.alpha = r < o.opaque_fraction ? 1.0f : r < o.opaque_fraction + 0.05 ? 0.0f
                                                                                  : float(uni(0, 1));
            s.colour.resize(nc);
            for (size_t c = 0; c < nc; ++c) s.colour[c] = float(s.alpha * uni(0, 1));
            if (s.alpha == 0.0f && nc) s.colour[0] = float(uni(0, 0.1));  // emission
            px.push_back(s);
            if (!o.tidy && U(rng) < 0.05) px.push_back(s);  // coincident duplicate
        }
    });
}

DeepRows random_scene_rows(std::mt19937_64& rng, const SyntheticScene& scene, int y0, int y1,
                           bool messy, double mean_samples) {
    RandomDeepOptions o;
    const int W = scene.camera.width;
    o.region = {-3, y0, W + 3, y1};
    std::uniform_int_distribution<int> edge(-3, 6);
    o.data_x0 = edge(rng) > 3 ? edge(rng) : -3;
    o.data_x1 = edge(rng) > 3 ? W - edge(rng) : W + 3;
    const double za = scene.blends.empty() ? 10 : scene.blends.front().start;
    const double zb = scene.blends.empty() ? 20 : scene.blends.back().end;
    o.z_min = 0.5 * za;
    o.z_max = 1.5 * zb;
    o.max_thickness = 0.3 * (zb - za);
    for (const BlendSettings& b : scene.blends) {
        o.special_depths.push_back(b.start);
        o.special_depths.push_back(b.end);
        o.special_depths.push_back(0.5 * (b.start + b.end));
    }
    o.mean_samples = mean_samples;
    o.tidy = !messy;
    o.opaque_fraction = 0.05;
    return random_deep_rows(rng, o);
}

}  // namespace multirig::test
