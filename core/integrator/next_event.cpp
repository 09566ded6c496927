// Light sampling for the path tracer (docs/estimator.md §3): next-event estimation with MIS,
// equiangular sampling along homogeneous media, shadow rays through casters, and the split of
// a contribution over the layers it belongs to.
#include <algorithm>
#include <bit>
#include <cmath>

#include "core/integrator/path_tracer.h"
#include "core/materials/bsdf.h"
#include "core/sampling/warp.h"

namespace umbra {
namespace {

// Offsets ray origins off surfaces, scaled to the hit's magnitude to stay robust far from the
// origin.
Vec3 offset_origin(const Vec3& p, const Vec3& n, const Vec3& dir) {
    const float eps = 1e-4f * std::max(1.0f, max_component(max(p, -p)));
    return p + n * (dot(n, dir) >= 0 ? eps : -eps);
}

// Before the first catcher vertex casters are ordinary objects: they attenuate like any
// other (treat them as interacted) and the light goes to the main image.
CasterState shadow_casters(const LightRequest& req) {
    return req.tracking ? req.cs : CasterState{0, ~0u, 0};
}

} // namespace

void PathTracer::shadow_ray(const Ray& ray, float dist, const CasterState& cs, PathContext& ctx,
                            ShadowResult* r) const {
    const float tmax = std::isinf(dist) ? kInfinity : dist * (1 - 1e-4f);
    r->common = Rgb(1.0f);
    r->zero = 0;
    r->num_partial = 0;
    // One traversal: skipped and FRESH casters are passed through (the FRESH ones crossed have
    // a_c = 0), anything else blocks, interacted casters included.
    const uint32_t all = num_casters_ ? uint32_t((uint64_t(1) << num_casters_) - 1) : 0u;
    const uint32_t fresh = all & ~(cs.skipped | cs.interacted);
    uint32_t crossed = 0;
    ++ctx.stats.shadow_rays;
    if (scene_.accel->occluded(ray, 0.0f, tmax, cs.skipped | fresh, &crossed)) {
        r->common = Rgb(0.0f);
        return;
    }
    r->zero = crossed & fresh;
    const MediumSet& ms = *scene_.medium_set;
    if (ms.size() == 0) return;
    const float seg = std::isinf(dist) ? 1e30f : tmax;
    const uint64_t touched = ms.overlapping(ray, seg);
    if (!touched) return;
    TrackingStats ts;
    for (size_t m = 0; m < ms.size(); ++m) {
        if (!(touched >> m & 1)) continue;
        const int c = scene_.medium_caster[m];
        if (c >= 0 && (cs.skipped >> c & 1)) continue; // skipped: transparent
        const bool fresh = c >= 0 && !(cs.interacted >> c & 1);
        if (fresh && (r->zero >> c & 1)) continue;
        const Rgb tr = ms.transmittance(int(m), ray, seg, ctx.sampler.rng(), ts);
        if (!fresh) {
            r->common *= tr;
            if (is_black(r->common)) break;
        } else if (is_black(tr)) {
            r->zero |= 1u << c;
        } else if (min_component(tr) < 1) {
            r->partial_caster[r->num_partial] = c;
            r->partial_alpha[r->num_partial++] = tr;
        }
    }
    ctx.stats.density_lookups += ts.density_lookups;
}

void PathTracer::distribute(const Rgb& value, uint32_t m, uint32_t interacted, int split,
                            const ShadowResult& sr, ContributionList& out) const {
    // Only the layers M ⊆ C ⊆ M ∪ F are non-zero: 2^|F| of them, never 2^N. And only those
    // that exist: with max_order k the subsets of F of at most k - |M| casters (697 of the
    // 65,536 for 16 partial casters and k = 3), and no layer a bootstrap pass disabled.
    const int f = sr.num_partial;
    const LayerLayout& layout = scene_.layer_layout;
    const int k = scene_.shadow_layers.max_order;
    const int room = k > 0 ? k - std::popcount(m) : f;
    if (room < 0) return;
    auto emit = [&](uint32_t s) {
        uint32_t mask = m;
        for (int i = 0; i < f; ++i)
            if (s >> i & 1) mask |= 1u << sr.partial_caster[i];
        if (mask != 0 && layout.index(mask) < 0) return; // disabled: nothing would keep it
        Rgb w(1.0f);
        for (int i = 0; i < f; ++i)
            w *= (s >> i & 1) ? Rgb(1.0f) - sr.partial_alpha[i] : sr.partial_alpha[i];
        if (!is_black(w)) out.push_back({mask, value * w, interacted, split});
    };
    if (room >= f) {
        for (uint32_t s = 0; s < (1u << f); ++s) emit(s);
        return;
    }
    // Subsets of F by size, up to `room` (Gosper's next-combination), in increasing order of
    // size and, within one size, of the subset's bits.
    for (int size = 0; size <= room; ++size) {
        if (size == 0) {
            emit(0);
            continue;
        }
        for (uint32_t s = (1u << size) - 1; s < (1u << f);) {
            emit(s);
            const uint32_t low = s & -s, ripple = s + low;
            s = (((ripple ^ s) >> 2) / low) | ripple;
        }
    }
}

void PathTracer::direct_light(const LightRequest& req, const Scattering& scattering,
                              PathContext& ctx) const {
    // One light by the light sampler's choice, or, with few lights, each in turn with
    // probability 1 (LightSelection::All).
    const LightSampler& lights = scene_.light_sampler;
    if (lights.every_light()) {
        for (size_t li = 0; li < scene_.lights.size(); ++li)
            direct_light_from(int(li), 1.0f, ctx.sampler.get2d(), req, scattering, ctx);
        return;
    }
    const float u_light = ctx.sampler.get1d();
    const Vec2 u = ctx.sampler.get2d();
    float select_pmf;
    const int picked = lights.sample(req.p, u_light, &select_pmf);
    if (picked < 0 || !(select_pmf > 0)) return;
    direct_light_from(picked, select_pmf, u, req, scattering, ctx);
}

void PathTracer::direct_light_from(int picked, float select_pmf, const Vec2& u,
                                   const LightRequest& req, const Scattering& scattering,
                                   PathContext& ctx) const {
    const size_t li = size_t(picked);
    const Light& light = scene_.lights[li];
    const DirectLighting strategy = scene_.settings.direct_lighting;
    // BSDF sampling alone leaves to the path every light it can hit; delta lights it cannot.
    if (strategy == DirectLighting::BsdfOnly && !light.is_delta()) return;
    CasterState scs = shadow_casters(req);
    // Light emitted by a caster is light the path gets by interacting with it
    // (docs/estimator.md §3): for this shadow ray the caster is INTERACTED, so its own surfaces
    // block it (a two-sided or non-convex emitter shadows itself) and no layer containing it
    // receives the light. A skipped caster's light is gone for the path (alpha_c = 0).
    uint32_t emitter;
    if (!emitter_caster(light, req.cs, &emitter)) return;
    scs.interacted |= emitter;
    const Vec3& p = req.p;
    LightSample ls;
    if (!sample_light(light, p, u, &ls, req.time) || ls.pdf <= 0) return;
    const Rgb fv = scattering.f(ls.wi);
    if (is_black(fv)) return;
    const Vec3 origin = is_black(req.offset_n) ? p : offset_origin(p, req.offset_n, ls.wi);
    // The shadow ray aims from the offset origin at the sampled point itself: kept parallel to
    // wi, it would meet an area light's plane off the point, and before it when the light is
    // seen at a grazing angle (by offset / cos), so the emitter would shadow itself.
    Vec3 dir = ls.wi;
    float dist = kInfinity;
    if (!std::isinf(ls.dist)) {
        const Vec3 to = p + ls.wi * ls.dist - origin;
        dist = length(to);
        if (dist > 0) dir = to / dist;
    }
    ShadowResult sr;
    shadow_ray({origin, dir, req.time}, dist, scs, ctx, &sr);
    if (is_black(sr.common)) return;
    const float light_pdf = ls.pdf * select_pmf;
    float w = light.is_delta() || strategy == DirectLighting::LightOnly
                  ? 1.0f
                  : power_heuristic(light_pdf, scattering.pdf(ls.wi));
    if (req.eq && aims_at(light)) {
        // MIS over the collision's distance against equiangular sampling of the same light
        // point (docs/estimator.md §3.0): distance sampling chose t with sigma_t T and the light
        // here; equiangular chose the light at the ray's origin and then t.
        const EquiangularSegment& eq = *req.eq;
        const float p_distance = eq.sigma_t * std::exp(-eq.sigma_t * (req.t - eq.a)) * select_pmf;
        const float p_equiangular = scene_.light_sampler.pmf(eq.o, picked) *
                                    equiangular_pdf(eq, p + ls.wi * ls.dist, req.t);
        w *= power_heuristic(p_distance, p_equiangular);
    }
    distribute(req.beta * fv * ls.li * sr.common * (w / light_pdf), req.cs.skipped | sr.zero,
               req.cs.interacted | req.cs.met | emitter, scene_.split_of(int(li), req.depth), sr,
               ctx.out);
}

bool PathTracer::emitter_caster(const Light& light, const CasterState& cs,
                                uint32_t* emitter) const {
    *emitter = 0;
    if (light.object < 0) return true;
    const int c = scene_.objects[light.object].caster;
    if (c < 0) return true;
    if (cs.skipped >> c & 1) return false;
    *emitter = 1u << c;
    return true;
}

bool PathTracer::aims_at(const Light& light) const {
    return light.type == LightType::Point || light.type == LightType::Spot ||
           (light.type == LightType::Area && !light.solid_angle_sampling);
}

EquiangularSegment PathTracer::equiangular_segment(const Ray& ray, float tmin, float tmax,
                                                   uint64_t ignored_media, bool tracking) const {
    EquiangularSegment seg;
    const MediumSet& media = *scene_.medium_set;
    if (media.chromatic()) return seg;
    const uint64_t along = media.overlapping(ray, tmax) & ~ignored_media;
    if (along == 0 || (along & (along - 1))) return seg; // none, or several media
    const int m = __builtin_ctzll(along);
    const Medium& medium = media.medium(m);
    // A caster's events are choices, and a catcher's first vertex starts tracking: both stay
    // with distance sampling alone.
    if (!medium.homogeneous() || medium.emissive || scene_.medium_caster[m] >= 0 ||
        (scene_.medium_catcher[m] && !tracking))
        return seg;
    float a = 0, b = 0, sigma = 0;
    int pieces = 0;
    MajorantLambda visit([&](const MajorantSegment& s) {
        a = s.t0, b = s.t1, sigma = s.sigma_major;
        return ++pieces < 2;
    });
    medium.march(media.local_ray(m, ray), tmin, tmax, visit);
    if (pieces != 1 || !(b > a) || !(sigma > 0)) return seg;
    seg.medium = m;
    seg.o = ray.o, seg.d = ray.d;
    seg.a = a, seg.b = b, seg.sigma_t = sigma;
    return seg;
}

float PathTracer::equiangular_pdf(const EquiangularSegment& seg, const Vec3& y, float t) {
    const float delta = dot(y - seg.o, seg.d);
    const float h = length(seg.o + seg.d * delta - y);
    if (!(h > 0) || t < seg.a || t > seg.b) return 0;
    const float theta_a = std::atan2(seg.a - delta, h), theta_b = std::atan2(seg.b - delta, h);
    if (!(theta_b > theta_a)) return 0;
    return h / ((theta_b - theta_a) * (h * h + (t - delta) * (t - delta)));
}

void PathTracer::equiangular_light(const EquiangularSegment& seg, float g, const Rgb& albedo,
                                   const LightRequest& req, PathContext& ctx) const {
    const LightSampler& lights = scene_.light_sampler;
    Sampler& sampler = ctx.sampler;
    if (lights.every_light()) {
        for (size_t li = 0; li < scene_.lights.size(); ++li) {
            const Vec2 u = sampler.get2d();
            equiangular_light_from({int(li), 1.0f, u, sampler.get1d()}, seg, g, albedo, req, ctx);
        }
        return;
    }
    const float u_light = sampler.get1d();
    const Vec2 u = sampler.get2d();
    const float u_t = sampler.get1d();
    float pmf0;
    const int picked = lights.sample(seg.o, u_light, &pmf0);
    if (picked < 0 || !(pmf0 > 0)) return;
    equiangular_light_from({picked, pmf0, u, u_t}, seg, g, albedo, req, ctx);
}

void PathTracer::equiangular_light_from(const EquiangularPick& pick, const EquiangularSegment& seg,
                                        float g, const Rgb& albedo, const LightRequest& req,
                                        PathContext& ctx) const {
    const int picked = pick.light;
    const Light& light = scene_.lights[size_t(picked)];
    // Distance sampling alone covers the other lights; BSDF-only lighting samples no light.
    if (!aims_at(light)) return;
    const DirectLighting strategy = scene_.settings.direct_lighting;
    if (strategy == DirectLighting::BsdfOnly && !light.is_delta()) return;
    uint32_t emitter;
    if (!emitter_caster(light, req.cs, &emitter)) return;
    // The light point, from the ray's origin: where it is seen from does not move it (aims_at).
    LightSample l0;
    l0.dist = 0;
    sample_light(light, seg.o, pick.u, &l0, req.time);
    if (!(l0.dist > 0) || std::isinf(l0.dist)) return;
    const Vec3 y = seg.o + l0.wi * l0.dist;
    const float delta = dot(y - seg.o, seg.d);
    const float h = length(seg.o + seg.d * delta - y);
    if (!(h > 0)) return;
    const float theta_a = std::atan2(seg.a - delta, h), theta_b = std::atan2(seg.b - delta, h);
    if (!(theta_b > theta_a)) return;
    const float t =
        std::clamp(delta + h * std::tan(theta_a + pick.u_t * (theta_b - theta_a)), seg.a, seg.b);
    const float pdf_t = equiangular_pdf(seg, y, t);
    if (!(pdf_t > 0)) return;
    const Vec3 x = seg.o + seg.d * t;
    LightSample ls;
    if (!sample_light(light, x, pick.u, &ls, req.time) || ls.pdf <= 0) return;
    const float phase = henyey_greenstein(dot(-seg.d, ls.wi), g);
    CasterState scs = shadow_casters(req);
    scs.interacted |= emitter;
    ShadowResult sr;
    shadow_ray({x, ls.wi, req.time}, ls.dist, scs, ctx, &sr);
    if (is_black(sr.common)) return;
    const float select_pmf = scene_.light_sampler.pmf(x, picked);
    const float w_light = light.is_delta() || strategy == DirectLighting::LightOnly
                              ? 1.0f
                              : power_heuristic(ls.pdf * select_pmf, phase);
    const float transmittance = std::exp(-seg.sigma_t * (t - seg.a));
    const float w = power_heuristic(pick.pmf * pdf_t, seg.sigma_t * transmittance * select_pmf);
    // sigma_s T f L / (pmf pdf_t pdf_light): the in-scattered light at x, per unit length.
    const Rgb value =
        req.beta * albedo *
        (seg.sigma_t * transmittance * phase * w_light * w / (pick.pmf * pdf_t * ls.pdf)) * ls.li *
        sr.common;
    distribute(value, req.cs.skipped | sr.zero, req.cs.interacted | req.cs.met | emitter,
               scene_.split_of(picked, req.depth), sr, ctx.out);
}

} // namespace umbra
