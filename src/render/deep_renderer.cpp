#include "multirig/render/deep_renderer.h"
#include "multirig/base/error.h"

#include <cstdio>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string_view>

#include "multirig/base/parallel_rows.h"

namespace multirig {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rays start at the camera centre (z = 0); hits closer than this are the camera's own plane.
constexpr double kNearT = 1e-9;

// ---------------------------------------------------------------------------------------------
// One traced path: its surface hits (ascending z, cut after the first opaque one) and the
// z extents of the volumes it crosses (clipped at the opaque end).

struct Hit {
    int object;
    double z;
    Imath::V3d p;  ///< hit point, for the texture (evaluated only for kept hits)
};

struct Span {
    int object;
    double z0, z1;
};

struct Trace {
    std::vector<Hit> hits;
    std::vector<Span> spans;
    void clear() {
        hits.clear();
        spans.clear();
    }
};

// Parameter range [lo, hi] of p0 + t*d inside the slab [mn, mx] on one axis; false if never.
bool slab(double p0, double d, double mn, double mx, double& lo, double& hi) {
    if (d == 0) {
        if (p0 < mn || p0 > mx) return false;
        lo = -kInf;
        hi = kInf;
        return true;
    }
    double inv = 1.0 / d;
    double a = (mn - p0) * inv, b = (mx - p0) * inv;
    if (a > b) std::swap(a, b);
    // Infinite bounds (z-slabs) give +-inf here, which is what we want; NaN cannot arise since
    // d != 0 and p0 is finite.
    lo = a;
    hi = b;
    return true;
}

bool box_range(const SceneObject& o, const Imath::V3d& p0, const Imath::V3d& d, double& lo,
               double& hi) {
    lo = -kInf;
    hi = kInf;
    for (int k = 0; k < 3; ++k) {
        double a, b;
        if (!slab(p0[k], d[k], o.min[k], o.max[k], a, b)) return false;
        lo = std::max(lo, a);
        hi = std::min(hi, b);
    }
    return lo <= hi;
}

// The hit of a solid the path crosses over [entry, exit]. With `open_solids` (a near clipping
// plane at t0, design.md 6) an opaque solid that t0 lies inside is hit at t0, its cut face, as a
// production renderer's near plane opens a solid; otherwise only its entry counts (a path that
// starts inside a solid gets nothing of it). A semi-transparent solid is a shell whose one sample
// is its entry (scene.h): once near is past the entry nothing of it is left to see. (A cut face
// for it would count it twice in a composite: the near rig's render holds its entry in front of
// za, and the far rig's cut face at za would dim everything that rig sees behind it in the blend;
// on smoke's bubble the error against the truth went from 0.0009 to 0.0054.)
double cut_entry(const SceneObject& o, double entry, double exit, double t0, bool open_solids) {
    return open_solids && o.opacity >= 1 && entry < t0 && exit > t0 ? t0 : entry;
}

// Adds the hits and volume spans with t in [t0, t1) of the segment p0 + t*d (open_solids: see
// cut_entry).
void trace_segment(const Scene& scene, const Imath::V3d& p0, const Imath::V3d& d, double t0,
                   double t1, Trace& out, bool open_solids = false) {
    const int n = int(scene.objects.size());
    for (int id = 0; id < n; ++id) {
        const SceneObject& o = scene.objects[size_t(id)];
        double t = kInf;
        switch (o.kind) {
            case SceneObject::Kind::Plane: {
                double den = o.normal ^ d;
                if (den == 0) break;
                t = (o.normal ^ (o.point - p0)) / den;
                break;
            }
            case SceneObject::Kind::Sphere: {
                Imath::V3d oc = p0 - o.center;
                double a = d ^ d, b = oc ^ d, c = (oc ^ oc) - o.radius * o.radius;
                double disc = b * b - a * c;
                if (disc < 0) break;
                // Entry only: the smaller root (numerically stable form).
                double sq = std::sqrt(disc);
                double q = b > 0 ? -(b + sq) : (-b + sq);
                double r1 = c / q, r2 = q / a;
                if (q == 0) r1 = r2 = 0;
                t = cut_entry(o, std::min(r1, r2), std::max(r1, r2), t0, open_solids);
                break;
            }
            case SceneObject::Kind::Box: {
                double lo, hi;
                if (box_range(o, p0, d, lo, hi)) t = cut_entry(o, lo, hi, t0, open_solids);
                break;
            }
            case SceneObject::Kind::Volume: {
                double lo, hi;
                if (!box_range(o, p0, d, lo, hi)) break;
                lo = std::max(lo, t0);
                hi = std::min(hi, t1);
                if (!(hi > lo)) break;
                double za = p0.z + lo * d.z, zb = p0.z + hi * d.z;
                if (zb > za) out.spans.push_back({id, za, zb});
                break;
            }
        }
        if (o.kind == SceneObject::Kind::Volume || o.opacity <= 0) continue;
        if (t >= t0 && t < t1) {
            Imath::V3d p = p0 + d * t;
            out.hits.push_back({id, p.z, p});
        }
    }
}

// Orders the hits, cuts the path after its first opaque surface and clips the spans there;
// joins contiguous spans of one volume (a polyline crosses it segment by segment).
void finish_trace(const Scene& scene, Trace& tr) {
    std::stable_sort(tr.hits.begin(), tr.hits.end(),
                     [](const Hit& a, const Hit& b) { return a.z < b.z; });
    double end = kInf;
    for (size_t k = 0; k < tr.hits.size(); ++k) {
        if (scene.objects[size_t(tr.hits[k].object)].opacity >= 1) {
            end = tr.hits[k].z;
            tr.hits.resize(k + 1);
            break;
        }
    }
    if (tr.spans.empty()) return;
    std::sort(tr.spans.begin(), tr.spans.end(), [](const Span& a, const Span& b) {
        return a.object != b.object ? a.object < b.object : a.z0 < b.z0;
    });
    size_t w = 0;
    for (size_t k = 0; k < tr.spans.size(); ++k) {
        Span s = tr.spans[k];
        s.z1 = std::min(s.z1, end);
        if (!(s.z1 > s.z0)) continue;
        if (w > 0 && tr.spans[w - 1].object == s.object && tr.spans[w - 1].z1 >= s.z0)
            tr.spans[w - 1].z1 = std::max(tr.spans[w - 1].z1, s.z1);
        else
            tr.spans[w++] = s;
    }
    tr.spans.resize(w);
}

// A camera ray (dir.z = 1: t is the planar depth) inside the rig's volume [near, far): nothing
// outside it is hit, a solid cut by near gives its cut face, volumes are cut at both planes.
// Unclipped ([0, inf)) it is the ray of earlier versions, bit for bit.
void trace_ray(const Scene& scene, const Imath::V3d& origin, const Imath::V3d& dir,
               const ClipPlanes& clip, Trace& tr) {
    tr.clear();
    const bool near_cut = clip.near > kNearT;
    trace_segment(scene, origin, dir, near_cut ? clip.near : kNearT, clip.far, tr, near_cut);
    finish_trace(scene, tr);
}

// ---------------------------------------------------------------------------------------------
// Merging the traces of a pixel's rays into tidy deep samples (see the header).

struct OutSample {
    double z, zback;
    float a, r, g, b;
    int object;  ///< surface id; for a volume piece the volume's id (-1 if several overlap)
};

struct Contribution {
    int element;
    int ray;
    float alpha;
    Imath::V3f color;  ///< premultiplied
};

struct Element {
    double z, zback;
    int object;  ///< surface object; for a volume interval see OutSample::object
};

struct VolumeMerge {
    int object;
    double zsum0 = 0, zsum1 = 0;
    int count = 0;
    double z0 = 0, z1 = 0;  ///< merged extent (means of the rays' extents)
};

struct MergeScratch {
    std::vector<Element> elements;
    std::vector<Contribution> contribs, by_element;
    std::vector<size_t> element_start;  ///< by_element[element_start[e], element_start[e+1])
    std::vector<double> zsum;
    std::vector<int> zcount;
    std::vector<int> group_of_object;
    std::vector<int> volume_of_object;  ///< index into volumes, -1 (no search per span)
    std::vector<VolumeMerge> volumes;   ///< in object order
    std::vector<int> ray_first, ray_count;  ///< [ray * volumes + v]: that ray's spans of v
    std::vector<double> breaks, overlap;    ///< overlap: of one piece with each merged extent
    std::vector<int> active;                ///< volumes whose merged extent overlaps that piece
    std::vector<float> transmittance;
    std::vector<int> order;
};

// Surface groups: one element per object (a path hits each surface object at most once) at the
// mean depth of the rays that hit it, and each ray's contribution to it.
void group_surfaces(const Scene& scene, std::span<const Trace> rays, MergeScratch& s) {
    const int nrays = int(rays.size());
    for (int r = 0; r < nrays; ++r) {
        for (const Hit& h : rays[size_t(r)].hits) {
            int& g = s.group_of_object[size_t(h.object)];
            if (g < 0) {
                g = int(s.elements.size());
                s.elements.push_back({0, 0, h.object});
                s.zsum.push_back(0);
                s.zcount.push_back(0);
            }
            s.zsum[size_t(g)] += h.z;
            s.zcount[size_t(g)] += 1;
            const SceneObject& o = scene.objects[size_t(h.object)];
            s.contribs.push_back({g, r, o.opacity, o.surface_color(h.p) * o.opacity});
        }
    }
    for (size_t g = 0; g < s.elements.size(); ++g) {
        s.elements[g].z = s.elements[g].zback = s.zsum[g] / s.zcount[g];
    }
}

// The merged extent of each volume object: the means of the rays' entry and exit depths.
void merge_volume_extents(std::span<const Trace> rays, MergeScratch& s) {
    for (const Trace& ray : rays) {
        const auto& spans = ray.spans;
        // spans are sorted by object; a ray's spans of one object count as one extent.
        for (size_t k = 0; k < spans.size();) {
            size_t e = k;
            double z0 = spans[k].z0, z1 = spans[k].z1;
            while (e < spans.size() && spans[e].object == spans[k].object) {
                z1 = std::max(z1, spans[e].z1);
                ++e;
            }
            int& vi = s.volume_of_object[size_t(spans[k].object)];
            if (vi < 0) {
                vi = int(s.volumes.size());
                s.volumes.push_back({spans[k].object});
            }
            VolumeMerge& vm = s.volumes[size_t(vi)];
            vm.zsum0 += z0;
            vm.zsum1 += z1;
            vm.count += 1;
            k = e;
        }
    }
    for (auto& v : s.volumes) {
        v.z0 = v.zsum0 / v.count;
        v.z1 = std::max(v.zsum1 / v.count, v.z0);
    }
    // Volumes in object order (the order of each ray's spans, so that optical depths add up in
    // span order) and each ray's spans per volume, so a piece visits only the volumes it overlaps
    // (dense smoke: ~20 volumes per ray, ~3 at any depth).
    std::sort(s.volumes.begin(), s.volumes.end(),
              [](const VolumeMerge& a, const VolumeMerge& b) { return a.object < b.object; });
    const size_t nv = s.volumes.size();
    for (size_t v = 0; v < nv; ++v) s.volume_of_object[size_t(s.volumes[v].object)] = int(v);
    s.ray_first.assign(rays.size() * nv, -1);
    s.ray_count.assign(rays.size() * nv, 0);
    for (size_t r = 0; r < rays.size(); ++r) {
        const auto& spans = rays[r].spans;
        for (size_t q = 0; q < spans.size(); ++q) {
            const size_t i = r * nv + size_t(s.volume_of_object[size_t(spans[q].object)]);
            if (s.ray_first[i] < 0) s.ray_first[i] = int(q);
            ++s.ray_count[i];
        }
    }
}

// The depths where volume pieces are cut (sorted, unique): every merged volume boundary and every
// merged surface depth inside a merged extent.
void volume_breaks(MergeScratch& s) {
    s.breaks.clear();
    for (const auto& v : s.volumes) {
        s.breaks.push_back(v.z0);
        s.breaks.push_back(v.z1);
    }
    const size_t nsurf = s.elements.size();  // only surfaces so far
    for (size_t g = 0; g < nsurf; ++g) {
        double z = s.elements[g].z;
        for (const auto& v : s.volumes)
            if (z > v.z0 && z < v.z1) {
                s.breaks.push_back(z);
                break;
            }
    }
    std::sort(s.breaks.begin(), s.breaks.end());
    s.breaks.erase(std::unique(s.breaks.begin(), s.breaks.end()), s.breaks.end());
}

// Ray r's optical depth tau in the current piece (s.active, s.overlap: each of its volume spans
// spread over its object's merged extent) and tau-weighted colour; vol_object as
// OutSample::object (-2: none yet).
void ray_volume_piece(const Scene& scene, const Trace& ray, size_t r, const MergeScratch& s,
                      double& tau, Imath::V3d& wc, int& vol_object) {
    const size_t nv = s.volumes.size();
    for (int v : s.active) {
        const VolumeMerge& vm = s.volumes[size_t(v)];
        const double len = vm.z1 - vm.z0, overlap = s.overlap[size_t(v)];
        const SceneObject& o = scene.objects[size_t(vm.object)];
        const size_t i = r * nv + size_t(v);
        for (int q = s.ray_first[i]; q >= 0 && q < s.ray_first[i] + s.ray_count[i]; ++q) {
            const Span& sp = ray.spans[size_t(q)];
            // The ray's own optical depth in this volume, spread over the merged extent.
            double t = o.density * (sp.z1 - sp.z0) * overlap / len;
            tau += t;
            vol_object = vol_object == -2 || vol_object == sp.object ? sp.object : -1;
            wc += Imath::V3d(o.color.x, o.color.y, o.color.z) * t;
        }
    }
}

// One volume element per interval between breaks in which some ray has optical depth, with each
// such ray's contribution (alpha 1 - exp(-tau), colour premultiplied).
void add_volume_pieces(const Scene& scene, std::span<const Trace> rays, MergeScratch& s) {
    const int nrays = int(rays.size());
    s.overlap.resize(s.volumes.size());
    for (size_t k = 0; k + 1 < s.breaks.size(); ++k) {
        double a = s.breaks[k], b = s.breaks[k + 1];
        s.active.clear();
        for (size_t v = 0; v < s.volumes.size(); ++v) {
            const VolumeMerge& vm = s.volumes[v];
            s.overlap[v] = std::min(b, vm.z1) - std::max(a, vm.z0);
            if (s.overlap[v] > 0 && vm.z1 - vm.z0 > 0) s.active.push_back(int(v));
        }
        int element = int(s.elements.size());
        bool used = false;
        int vol_object = -2;
        for (int r = 0; r < nrays; ++r) {
            double tau = 0;
            Imath::V3d wc(0.0);
            ray_volume_piece(scene, rays[size_t(r)], size_t(r), s, tau, wc, vol_object);
            if (!(tau > 0)) continue;
            double alpha = -std::expm1(-tau);
            Imath::V3d c = wc * (alpha / tau);
            s.contribs.push_back(
                {element, r, float(alpha), Imath::V3f(float(c.x), float(c.y), float(c.z))});
            used = true;
        }
        if (used) s.elements.push_back({a, b, vol_object});
    }
}

// Contributions grouped by element into by_element, ray order kept inside an element (a counting
// sort: no allocation per pixel, unlike stable_sort).
void group_contributions(MergeScratch& s) {
    const size_t ne = s.elements.size();
    s.element_start.assign(ne + 1, 0);
    for (const Contribution& c : s.contribs) ++s.element_start[size_t(c.element) + 1];
    for (size_t e = 0; e < ne; ++e) s.element_start[e + 1] += s.element_start[e];
    s.by_element.resize(s.contribs.size());
    std::vector<size_t>& next = s.element_start;  // reused below: restored after the scatter
    for (const Contribution& c : s.contribs) s.by_element[next[size_t(c.element)]++] = c;
    for (size_t e = ne; e > 0; --e) next[e] = next[e - 1];
    next[0] = 0;
}

// Visits the elements in (Z, ZBack) order with each ray's transmittance and writes the samples
// whose "over" gives the mean of the rays' own composites (see the header).
void composite_elements(int nrays, MergeScratch& s, std::vector<OutSample>& out) {
    const size_t ne = s.elements.size();
    s.order.resize(ne);
    for (size_t k = 0; k < ne; ++k) s.order[k] = int(k);
    std::sort(s.order.begin(), s.order.end(), [&](int a, int b) {
        const Element& ea = s.elements[size_t(a)];
        const Element& eb = s.elements[size_t(b)];
        if (ea.z != eb.z) return ea.z < eb.z;
        if (ea.zback != eb.zback) return ea.zback < eb.zback;
        return a < b;
    });
    group_contributions(s);
    s.transmittance.assign(size_t(nrays), 1.0f);
    double A = 0;
    const double inv_n = 1.0 / nrays;
    for (int e : s.order) {
        double dA = 0;
        Imath::V3d dC(0.0);
        for (size_t q = s.element_start[size_t(e)]; q < s.element_start[size_t(e) + 1]; ++q) {
            const Contribution& c = s.by_element[q];
            float& T = s.transmittance[size_t(c.ray)];
            dA += double(T) * c.alpha;
            dC += Imath::V3d(c.color.x, c.color.y, c.color.z) * double(T);
            T *= 1.0f - c.alpha;
        }
        dA *= inv_n;
        dC *= inv_n;
        double rest = 1.0 - A;
        if (!(dA > 0) && dC.x <= 0 && dC.y <= 0 && dC.z <= 0) continue;
        if (rest <= 1e-7) break;
        double a = std::clamp(dA / rest, 0.0, 1.0);
        Imath::V3d c = dC / rest;
        const Element& el = s.elements[size_t(e)];
        out.push_back({el.z, el.zback, float(a), float(c.x), float(c.y), float(c.z), el.object});
        A += dA;
    }
}

// The tidy deep samples of one pixel from the traces of its rays (see the header).
void merge_pixel(const Scene& scene, std::span<const Trace> rays, MergeScratch& s,
                 std::vector<OutSample>& out) {
    s.elements.clear();
    s.contribs.clear();
    s.zsum.clear();
    s.zcount.clear();
    s.group_of_object.assign(scene.objects.size(), -1);
    s.volume_of_object.assign(scene.objects.size(), -1);
    s.volumes.clear();
    group_surfaces(scene, rays, s);
    bool any_volume = false;
    for (const Trace& ray : rays) any_volume = any_volume || !ray.spans.empty();
    if (any_volume) {
        merge_volume_extents(rays, s);
        volume_breaks(s);
        add_volume_pieces(scene, rays, s);
    }
    composite_elements(int(rays.size()), s, out);
}

// ---------------------------------------------------------------------------------------------
// Jitter.

uint64_t splitmix(uint64_t& state) {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

uint64_t fnv1a(std::string_view s) {
    uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char c : s) {
        h ^= c;
        h *= 0x100000001b3ull;
    }
    return h;
}

double unit(uint64_t& state) { return double(splitmix(state) >> 11) * 0x1.0p-53; }

void fill_offsets(uint64_t rig_hash, Eye eye, int x, int y, const RenderOptions& opt,
                  std::vector<Imath::V2d>& out, std::vector<int>& perm) {
    const int n = std::max(1, opt.spp);
    out.resize(size_t(n));
    if (!opt.jitter) {
        int gx = int(std::ceil(std::sqrt(double(n))));
        int gy = (n + gx - 1) / gx;
        for (int k = 0; k < n; ++k)
            out[size_t(k)] = Imath::V2d((k % gx + 0.5) / gx, (k / gx + 0.5) / gy);
        return;
    }
    uint64_t state = opt.seed;
    uint64_t key = rig_hash;
    key = key * 31 + uint64_t(eye_index(eye));
    key = key * 0x100000001b3ull + uint64_t(uint32_t(x));
    key = key * 0x100000001b3ull + uint64_t(uint32_t(y));
    state ^= key;
    splitmix(state);
    // Latin hypercube: stratified in u and in v for any n, so edges in either direction get
    // coverage within 1/n of the truth.
    perm.resize(size_t(n));
    for (int k = 0; k < n; ++k) perm[size_t(k)] = k;
    for (int k = n - 1; k > 0; --k) {
        int j = int(splitmix(state) % uint64_t(k + 1));
        std::swap(perm[size_t(k)], perm[size_t(j)]);
    }
    for (int k = 0; k < n; ++k) {
        double u = (k + unit(state)) / n;
        double v = (perm[size_t(k)] + unit(state)) / n;
        out[size_t(k)] = Imath::V2d(std::min(u, std::nextafter(1.0, 0.0)),
                                    std::min(v, std::nextafter(1.0, 0.0)));
    }
}

}  // namespace

void parse_image_size(const std::string& text, int& width, int& height,
                      const std::string& where) {
    int a = 0, b = 0;
    char x = 0, extra = 0;
    if (std::sscanf(text.c_str(), "%d%c%d%c", &a, &x, &b, &extra) != 3 || (x != 'x' && x != 'X') ||
        a < 1 || b < 1 || a > 65536 || b > 65536)
        throw Error(where, "must be WxH with whole numbers in [1, 65536], e.g. 1024x429, not '" +
                               text + "'");
    width = a;
    height = b;
}

Camera scale_camera(const Camera& camera, int width, int height) {
    assert(width >= 1 && height >= 1 && camera.width >= 1 && camera.height >= 1);
    Camera c = camera;
    double sx = double(width) / camera.width, sy = double(height) / camera.height;
    c.width = width;
    c.height = height;
    c.focal_px = camera.focal_px * sx;
    c.cx = camera.cx * sx;
    c.cy = camera.cy * sy;
    return c;
}

RigSet scale_rig_set(const RigSet& rigs, int width, int height) {
    RigSet out = rigs;
    out.camera = scale_camera(rigs.camera, width, height);
    double sx = double(width) / rigs.camera.width;
    for (auto& r : out.rigs) r.hit_px *= sx;
    return out;
}

std::vector<ChannelSpec> deep_render_channels(const Scene& scene) {
    std::vector<ChannelSpec> c = {{"R", SampleType::Half},
                                  {"G", SampleType::Half},
                                  {"B", SampleType::Half},
                                  {"A", SampleType::Half},
                                  {"Z", SampleType::Float}};
    if (scene.has_volumes()) c.push_back({"ZBack", SampleType::Float});
    return c;
}

std::vector<Imath::V2d> subpixel_offsets(const Rig& rig, Eye eye, int x, int y,
                                         const RenderOptions& options) {
    std::vector<Imath::V2d> out;
    std::vector<int> perm;
    fill_offsets(fnv1a(rig.name), eye, x, y, options, out, perm);
    return out;
}

DeepRows render_deep(const Scene& scene, const Camera& camera, const Rig& rig, Eye eye,
                     Bounds region, const RenderOptions& options) {
    assert(options.spp >= 1);
    const int w = region.width(), h = region.height();
    const uint64_t rig_hash = fnv1a(rig.name);
    const Imath::V3d origin(rig.camera_x(eye), 0, 0);
    std::vector<std::vector<OutSample>> row_samples(static_cast<size_t>(h));
    std::vector<std::vector<uint32_t>> row_counts(static_cast<size_t>(h));

    parallel_rows(region.y0, region.y0 + h, options.threads, [&](int y) {
        std::vector<Trace> traces(size_t(std::max(1, options.spp)));
        std::vector<Imath::V2d> offsets;
        std::vector<int> perm;
        MergeScratch scratch;
        auto& samples = row_samples[size_t(y - region.y0)];
        auto& counts = row_counts[size_t(y - region.y0)];
        counts.resize(size_t(w));
        for (int x = region.x0; x < region.x0 + w; ++x) {
            fill_offsets(rig_hash, eye, x, y, options, offsets, perm);
            for (size_t k = 0; k < offsets.size(); ++k) {
                Imath::V3d dir(rig.ray_slope(camera, eye, x + offsets[k].x),
                               camera.row_slope(y + offsets[k].y), 1.0);
                trace_ray(scene, origin, dir, options.clip, traces[k]);
            }
            size_t before = samples.size();
            merge_pixel(scene, std::span<const Trace>(traces.data(), offsets.size()), scratch,
                        samples);
            counts[size_t(x - region.x0)] = uint32_t(samples.size() - before);
        }
    });

    DeepRows rows;
    rows.region = region;
    rows.sorted = true;
    auto specs = deep_render_channels(scene);
    bool zback = specs.size() == 6;
    size_t total = 0;
    for (const auto& r : row_samples) total += r.size();
    for (auto& spec : specs) {
        DeepChannel ch{spec, {}, {}};
        ch.values.reserve(total);
        rows.channels.push_back(std::move(ch));
    }
    rows.offsets.clear();
    rows.offsets.reserve(region.area() + 1);
    rows.offsets.push_back(0);
    uint64_t acc = 0;
    for (int j = 0; j < h; ++j) {
        for (uint32_t c : row_counts[size_t(j)]) rows.offsets.push_back(acc += c);
        for (const OutSample& s : row_samples[size_t(j)]) {
            rows.channels[0].values.push_back(s.r);
            rows.channels[1].values.push_back(s.g);
            rows.channels[2].values.push_back(s.b);
            rows.channels[3].values.push_back(s.a);
            rows.channels[4].values.push_back(float(s.z));
            if (zback) rows.channels[5].values.push_back(float(s.zback));
        }
        std::vector<OutSample>().swap(row_samples[size_t(j)]);
    }
    return rows;
}

std::vector<PathSample> trace_path(const Scene& scene, std::span<const Imath::V3d> polyline,
                                   bool infinite_tail) {
    std::vector<PathSample> out;
    if (polyline.size() < 2) return out;
    Trace tr;
    for (size_t k = 0; k + 1 < polyline.size(); ++k) {
        Imath::V3d d = polyline[k + 1] - polyline[k];
        bool last = k + 2 == polyline.size();
        trace_segment(scene, polyline[k], d, 0.0, last && infinite_tail ? kInf : 1.0, tr);
    }
    finish_trace(scene, tr);
    MergeScratch scratch;
    std::vector<OutSample> samples;
    merge_pixel(scene, std::span<const Trace>(&tr, 1), scratch, samples);
    out.reserve(samples.size());
    for (const auto& s : samples) {
        PathSample p;
        p.object = s.object;
        p.z = s.z;
        p.zback = s.zback;
        p.alpha = s.a;
        p.color = Imath::V3f(s.r, s.g, s.b);
        out.push_back(p);
    }
    return out;
}

Rgba composite(std::span<const PathSample> samples) {
    Rgba acc;
    for (const auto& s : samples) {
        float t = 1 - acc.alpha;
        acc.color += s.color * t;
        acc.alpha += s.alpha * t;
    }
    return acc;
}

}  // namespace multirig
