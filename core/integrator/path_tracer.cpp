#include "core/integrator/path_tracer.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "core/integrator/shading_point.h"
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

} // namespace

PathTracer::PathTracer(const Scene& scene)
    : scene_(scene), num_casters_(int(scene.shadow_layers.casters.size())) {
    const Camera& cam = scene.camera;
    pixel_spread_ = 2 * std::tan(cam.fov_y_degrees * 0.5f * 0.017453292f) / float(cam.height);
    for (size_t m = 0; m < scene.medium_caster.size(); ++m)
        if (scene.medium_caster[m] >= 0) {
            caster_media_ |= uint64_t(1) << m;
            caster_media_of_[scene.medium_caster[m]] |= uint64_t(1) << m; // instances: several
        }
}

bool PathTracer::intersect(const Ray& ray, uint32_t skipped, RenderStats& stats,
                           SurfaceHit* hit) const {
    ++stats.rays;
    // A skipped caster is transparent for the rest of the path.
    return scene_.accel->intersect(ray, 0.0f, kInfinity, hit, skipped);
}

void PathTracer::shadow_ray(const Vec3& p, const Vec3& d, float dist, float time,
                            const CasterState& cs, Pcg32& rng, RenderStats& stats,
                            ShadowResult* r) const {
    const Ray ray{p, d, time};
    const float tmax = std::isinf(dist) ? kInfinity : dist * (1 - 1e-4f);
    r->common = Rgb(1.0f);
    r->zero = 0;
    r->num_partial = 0;
    // One traversal: skipped and FRESH casters are passed through (the FRESH ones crossed have
    // a_c = 0), anything else blocks, interacted casters included.
    const uint32_t all = num_casters_ ? uint32_t((uint64_t(1) << num_casters_) - 1) : 0u;
    const uint32_t fresh = all & ~(cs.skipped | cs.interacted);
    uint32_t crossed = 0;
    ++stats.shadow_rays;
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
        const Rgb tr = ms.transmittance(int(m), ray, seg, rng, ts);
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
    stats.density_lookups += ts.density_lookups;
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

template <class F, class P>
void PathTracer::direct_light(const Vec3& p, const Vec3& offset_n, float time,
                              const CasterState& cs, bool tracking, int depth, const Rgb& beta,
                              Sampler& sampler, RenderStats& stats, const F& f, const P& pdf,
                              ContributionList& out, const EquiangularSegment* eq, float t) const {
    // One light by the light sampler's choice, or, with few lights, each in turn with
    // probability 1 (LightSelection::All).
    const LightSampler& lights = scene_.light_sampler;
    if (lights.every_light()) {
        for (size_t li = 0; li < scene_.lights.size(); ++li)
            direct_light_from(int(li), 1.0f, sampler.get2d(), p, offset_n, time, cs, tracking,
                              depth, beta, sampler, stats, f, pdf, out, eq, t);
        return;
    }
    const float u_light = sampler.get1d();
    const Vec2 u = sampler.get2d();
    float select_pmf;
    const int picked = lights.sample(p, u_light, &select_pmf);
    if (picked < 0 || !(select_pmf > 0)) return;
    direct_light_from(picked, select_pmf, u, p, offset_n, time, cs, tracking, depth, beta, sampler,
                      stats, f, pdf, out, eq, t);
}

template <class F, class P>
void PathTracer::direct_light_from(int picked, float select_pmf, const Vec2& u, const Vec3& p,
                                   const Vec3& offset_n, float time, const CasterState& cs,
                                   bool tracking, int depth, const Rgb& beta, Sampler& sampler,
                                   RenderStats& stats, const F& f, const P& pdf,
                                   ContributionList& out, const EquiangularSegment* eq,
                                   float t) const {
    const size_t li = size_t(picked);
    const Light& light = scene_.lights[li];
    const DirectLighting strategy = scene_.settings.direct_lighting;
    // BSDF sampling alone leaves to the path every light it can hit; delta lights it cannot.
    if (strategy == DirectLighting::BsdfOnly && !light.is_delta()) return;
    // Before the first catcher vertex casters are ordinary objects: they attenuate like any
    // other (treat them as interacted) and the light goes to the main image.
    CasterState scs = tracking ? cs : CasterState{0, ~0u, 0};
    // Light emitted by a caster is light the path gets by interacting with it
    // (docs/estimator.md §3): for this shadow ray the caster is INTERACTED, so its own surfaces
    // block it (a two-sided or non-convex emitter shadows itself) and no layer containing it
    // receives the light. A skipped caster's light is gone for the path (alpha_c = 0).
    uint32_t emitter;
    if (!emitter_caster(light, cs, &emitter)) return;
    scs.interacted |= emitter;
    LightSample ls;
    if (!sample_light(light, p, u, &ls, time) || ls.pdf <= 0) return;
    const Rgb fv = f(ls.wi);
    if (is_black(fv)) return;
    const Vec3 origin = is_black(offset_n) ? p : offset_origin(p, offset_n, ls.wi);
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
    shadow_ray(origin, dir, dist, time, scs, sampler.rng(), stats, &sr);
    if (is_black(sr.common)) return;
    const float light_pdf = ls.pdf * select_pmf;
    float w = light.is_delta() || strategy == DirectLighting::LightOnly
                  ? 1.0f
                  : power_heuristic(light_pdf, pdf(ls.wi));
    if (eq && aims_at(light)) {
        // MIS over the collision's distance against equiangular sampling of the same light
        // point (docs/estimator.md §3.0): distance sampling chose t with sigma_t T and the light
        // here; equiangular chose the light at the ray's origin and then t.
        const float p_distance = eq->sigma_t * std::exp(-eq->sigma_t * (t - eq->a)) * select_pmf;
        const float p_equiangular =
            scene_.light_sampler.pmf(eq->o, picked) * equiangular_pdf(*eq, p + ls.wi * ls.dist, t);
        w *= power_heuristic(p_distance, p_equiangular);
    }
    distribute(beta * fv * ls.li * sr.common * (w / light_pdf), cs.skipped | sr.zero,
               cs.interacted | cs.met | emitter, scene_.split_of(int(li), depth), sr, out);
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

PathTracer::EquiangularSegment PathTracer::equiangular_segment(const Ray& ray, float tmin,
                                                               float tmax, uint64_t ignored_media,
                                                               bool tracking) const {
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

void PathTracer::equiangular_light(const EquiangularSegment& seg, float time, float g,
                                   const Rgb& albedo, const CasterState& cs, bool tracking,
                                   int depth, const Rgb& beta, Sampler& sampler, RenderStats& stats,
                                   ContributionList& out) const {
    const LightSampler& lights = scene_.light_sampler;
    if (lights.every_light()) {
        for (size_t li = 0; li < scene_.lights.size(); ++li) {
            const Vec2 u = sampler.get2d();
            equiangular_light_from(int(li), 1.0f, u, sampler.get1d(), seg, time, g, albedo, cs,
                                   tracking, depth, beta, sampler, stats, out);
        }
        return;
    }
    const float u_light = sampler.get1d();
    const Vec2 u = sampler.get2d();
    const float u_t = sampler.get1d();
    float pmf0;
    const int picked = lights.sample(seg.o, u_light, &pmf0);
    if (picked < 0 || !(pmf0 > 0)) return;
    equiangular_light_from(picked, pmf0, u, u_t, seg, time, g, albedo, cs, tracking, depth, beta,
                           sampler, stats, out);
}

void PathTracer::equiangular_light_from(int picked, float pmf0, const Vec2& u, float u_t,
                                        const EquiangularSegment& seg, float time, float g,
                                        const Rgb& albedo, const CasterState& cs, bool tracking,
                                        int depth, const Rgb& beta, Sampler& sampler,
                                        RenderStats& stats, ContributionList& out) const {
    const Light& light = scene_.lights[size_t(picked)];
    // Distance sampling alone covers the other lights; BSDF-only lighting samples no light.
    if (!aims_at(light)) return;
    const DirectLighting strategy = scene_.settings.direct_lighting;
    if (strategy == DirectLighting::BsdfOnly && !light.is_delta()) return;
    uint32_t emitter;
    if (!emitter_caster(light, cs, &emitter)) return;
    // The light point, from the ray's origin: where it is seen from does not move it (aims_at).
    LightSample l0;
    l0.dist = 0;
    sample_light(light, seg.o, u, &l0, time);
    if (!(l0.dist > 0) || std::isinf(l0.dist)) return;
    const Vec3 y = seg.o + l0.wi * l0.dist;
    const float delta = dot(y - seg.o, seg.d);
    const float h = length(seg.o + seg.d * delta - y);
    if (!(h > 0)) return;
    const float theta_a = std::atan2(seg.a - delta, h), theta_b = std::atan2(seg.b - delta, h);
    if (!(theta_b > theta_a)) return;
    const float t =
        std::clamp(delta + h * std::tan(theta_a + u_t * (theta_b - theta_a)), seg.a, seg.b);
    const float pdf_t = equiangular_pdf(seg, y, t);
    if (!(pdf_t > 0)) return;
    const Vec3 x = seg.o + seg.d * t;
    LightSample ls;
    if (!sample_light(light, x, u, &ls, time) || ls.pdf <= 0) return;
    const float phase = henyey_greenstein(dot(-seg.d, ls.wi), g);
    CasterState scs = tracking ? cs : CasterState{0, ~0u, 0};
    scs.interacted |= emitter;
    ShadowResult sr;
    shadow_ray(x, ls.wi, ls.dist, time, scs, sampler.rng(), stats, &sr);
    if (is_black(sr.common)) return;
    const float select_pmf = scene_.light_sampler.pmf(x, picked);
    const float w_light = light.is_delta() || strategy == DirectLighting::LightOnly
                              ? 1.0f
                              : power_heuristic(ls.pdf * select_pmf, phase);
    const float transmittance = std::exp(-seg.sigma_t * (t - seg.a));
    const float w = power_heuristic(pmf0 * pdf_t, seg.sigma_t * transmittance * select_pmf);
    // sigma_s T f L / (pmf pdf_t pdf_light): the in-scattered light at x, per unit length.
    const Rgb value =
        beta * albedo *
        (seg.sigma_t * transmittance * phase * w_light * w / (pmf0 * pdf_t * ls.pdf)) * ls.li *
        sr.common;
    distribute(value, cs.skipped | sr.zero, cs.interacted | cs.met | emitter,
               scene_.split_of(picked, depth), sr, out);
}

PathResult PathTracer::trace(Ray ray, Sampler& sampler, RenderStats& stats,
                             ContributionList& out) const {
    const RenderSettings& settings = scene_.settings;
    const ShadowLayerSettings& layers = scene_.shadow_layers;
    const MediumSet& media = *scene_.medium_set;
    const size_t first = out.size();
    PathResult result;
    Rgb beta(1.0f);
    int depth = 0;        // real scattering events so far; skipped events do not count
    bool specular = true; // last event was a delta lobe (or the camera): no MIS on emission
    float prev_pdf = 0;   // solid-angle pdf of the direction that produced `ray`
    Vec3 prev_p = ray.o;
    // The path's ray cone (Amanatides' cones, one per path): its width at ray.o and its spread
    // angle. It only sizes texture footprints: a glossy or diffuse bounce widens it, so
    // indirect rays read coarse mip levels, as production renderers do.
    float cone_width = 0, cone_spread = pixel_spread_;
    Pcg32& rng = sampler.rng();
    TrackingStats ts;
    CasterState cs;
    uint64_t ignored_media = 0; // media of skipped casters
    float choice_weight = 1;    // product of the 1/p and 1/(1-p) factors in beta
    // With catchers, casters are ordinary objects until the path's first vertex on a catcher
    // (docs/estimator.md §5); light gathered before it goes to the main image only.
    bool tracking = layers.catchers.empty();
    uint32_t excluded = 0; // no self-shadow: layers containing these casters get nothing
    // The first catcher vertex starts tracking, and is where no-self-shadow looks. (Without
    // catchers a vertex on a caster is always an INTERACTED event, whose layers are zero anyway.)
    auto on_vertex = [&](bool is_catcher, int caster) {
        if (!is_catcher || tracking) return;
        tracking = true;
        if (caster >= 0 && (layers.no_self_shadow >> caster & 1)) excluded |= 1u << caster;
    };

    // Emission reached by the path (not by a shadow ray) belongs to the layer of the casters
    // it skipped: FRESH casters were not crossed (alpha = 1) and interacted ones are out.
    auto add_emission = [&](const Rgb& v, int light) {
        if (!is_black(v) && !(cs.skipped & excluded))
            out.push_back({cs.skipped, v, cs.interacted | cs.met, scene_.split_of(light, depth)});
    };
    // MIS weight of emission found by the path itself; `light_pdf` is the density with which
    // light sampling would have chosen the same direction.
    const DirectLighting strategy = settings.direct_lighting;
    auto emission_weight = [&](float light_pdf) {
        if (specular || strategy == DirectLighting::BsdfOnly) return 1.0f;
        if (strategy == DirectLighting::LightOnly) return 0.0f;
        return power_heuristic(prev_pdf, light_pdf);
    };
    // Scattering on a caster before the first catcher vertex is an ordinary interaction: the
    // caster stays FRESH for the layers, and the scattered AOVs record it.
    auto record_met = [&](int c) {
        if (!tracking && c >= 0) cs.met |= 1u << c;
    };
    // A FRESH caster met on the camera path is skipped (transparent from now on) or interacted
    // with, each with its probability; the throughput carries the inverse.
    auto skip_caster = [&](int c) {
        const float p = layers.skip_probability[c];
        if (rng.uniform() < p) {
            cs.skipped |= 1u << c;
            ignored_media |= caster_media_of_[c];
            beta /= p;
            choice_weight /= p;
            return true;
        }
        cs.interacted |= 1u << c;
        beta /= 1 - p;
        choice_weight /= 1 - p;
        return false;
    };
    auto is_fresh = [&](int c) {
        return tracking && c >= 0 && !((cs.skipped | cs.interacted) >> c & 1);
    };
    const size_t mark = out.size();
    // Chromatic media: a hero channel samples free flights, spectral MIS weighs the others
    // (docs/estimator.md §2.1); `beta` stays the balance-heuristic throughput.
    SpectralTrack spectral;
    Rgb r(1.0f);
    const bool chromatic = media.chromatic();
    if (chromatic) spectral.hero = std::min(int(rng.uniform() * 3), 2);
    EmissionGather gathered;
    const bool emissive = media.emissive();
    // Emission an emissive medium gave along the last tracked stretch. Light a caster emits is
    // light the path gets by interacting with it (docs/estimator.md §3.1): it counts as
    // INTERACTED for that contribution, so no layer containing it receives the light.
    auto flush_emission = [&] {
        for (uint64_t ms = gathered.media; ms; ms &= ms - 1) {
            const int m = __builtin_ctzll(ms);
            const int c = scene_.medium_caster[m];
            const uint32_t own = c >= 0 ? 1u << c : 0u;
            const Rgb v = beta * gathered.value[m];
            if (!is_black(v) && !(cs.skipped & excluded))
                out.push_back(
                    {cs.skipped, v, cs.interacted | cs.met | own, scene_.split_of(-1, depth)});
        }
        gathered.media = 0;
    };
    auto apply_spectral = [&] {
        beta *= spectral.factor;
        r *= spectral.factor;
        const float s = mean(r);
        if (s > 0) {
            beta /= s;
            r /= s;
        } else {
            beta = Rgb(0.0f);
        }
        spectral.r_path = r;
        spectral.factor = Rgb(1.0f);
    };
    // Caster events (docs/estimator.md §2.2). Split: a path that has skipped nothing is the
    // standard render's path, so at a FRESH caster it interacts with weight 1 and leaves the skip
    // branch, weight 1 too, to be traced after it. Each caster splits that path at most once, so
    // a sample traces at most one branch per caster. Light first: the event's emission and
    // next-event estimate are the interact branch's, weight 1, and then the path chooses. "auto"
    // splits at media (the skip branch, out of the medium, is cheap beside the scattering inside)
    // and takes the light first at surfaces (there the skip branch is a whole new path).
    struct Branch {
        Ray ray;
        Rgb beta, r;
        int depth;
        bool specular;
        float prev_pdf, cone_width, cone_spread, choice_weight;
        float resume_t; // a medium event: delta tracking resumes from this distance
        Vec3 prev_p;
        CasterState cs;
        uint64_t ignored_media;
        SpectralTrack spectral;
        uint32_t dimension;
    };
    Branch branches[kMaxCasters];
    int num_branches = 0;
    float resume_t = 0;
    const CasterEvents events = layers.caster_events;
    // Light first: the caster met at the current event, whose choice waits for the event's light.
    int deferred = -1;
    // Where its skip branch takes its dimensions from: those the event's light used, so the
    // branch's next events draw from the same stratified dimensions as in "choose".
    uint32_t deferred_dimension = 0;
    // A FRESH caster met: true if the path goes on through it. `branch_ray` and `branch_cone`
    // are where a skip branch starts: past the surface, or at the collision (`t`) in a medium.
    auto meet_caster = [&](int c, const Ray& branch_ray, float branch_cone, float t) {
        if (events == CasterEvents::Choose) return skip_caster(c);
        cs.interacted |= 1u << c;
        const bool splits = !cs.skipped && num_branches < kMaxCasters &&
                            (events == CasterEvents::Split ||
                             (events == CasterEvents::Auto && caster_media_of_[c] != 0));
        if (!splits) {
            deferred = c;
            deferred_dimension = sampler.dimension();
            return false;
        }
        Branch& b = branches[num_branches++];
        b = {branch_ray,
             beta,
             r,
             depth,
             specular,
             prev_pdf,
             branch_cone,
             cone_spread,
             choice_weight,
             t,
             prev_p,
             cs,
             ignored_media | caster_media_of_[c],
             spectral,
             sampler.dimension()};
        b.cs.interacted &= ~(1u << c);
        b.cs.skipped |= 1u << c;
        return false;
    };
    // Light first (docs/estimator.md §2.2): the event's emission and next-event estimate are
    // taken as the interact branch's, with weight 1; then the path chooses how it goes on. True:
    // it skips, from `beta_event` (the throughput the event was met with).
    auto choose_after_light = [&](const Rgb& beta_event) {
        const int c = deferred;
        deferred = -1;
        const float p = layers.skip_probability[c];
        if (rng.uniform() < p) {
            cs.interacted &= ~(1u << c);
            cs.skipped |= 1u << c;
            ignored_media |= caster_media_of_[c];
            beta = beta_event / p;
            choice_weight /= p;
            sampler.set_dimension(deferred_dimension);
            return true;
        }
        beta /= 1 - p;
        choice_weight /= 1 - p;
        return false;
    };

    for (;;) {
        for (;;) {
            SurfaceHit hit;
            bool found = intersect(ray, cs.skipped, stats, &hit);
            // Media along the segment up to the surface; a real collision in a FRESH caster medium
            // may be skipped, turning it into a null collision, and tracking goes on from there.
            MediumEvent ev;
            EquiangularSegment eq;
            bool emission_taken = false; // the light at the segment's end is already counted
            bool aimed = false;
            if (media.size()) {
                const float tmax = found ? hit.t : 1e30f;
                float tmin = resume_t;
                resume_t = 0;
                if (settings.equiangular)
                    eq = equiangular_segment(ray, tmin, tmax, ignored_media, tracking);
                if (eq.medium >= 0) {
                    // The light the segment ends on (an area light, or the environment) comes
                    // with the medium's exact transmittance, whether or not the path collides
                    // below, instead of only on the paths that fly through (docs/estimator.md
                    // §3.0): a lamp seen through fog is no longer all or nothing.
                    const float transmittance = std::exp(-eq.sigma_t * (eq.b - eq.a));
                    if (found) {
                        const SceneObject& obj = scene_.objects[hit.object];
                        if (obj.area_light >= 0 && !is_fresh(obj.caster) &&
                            (depth > 0 || obj.visible_to_camera)) {
                            const Light& light = scene_.lights[obj.area_light];
                            const Vec3 p = ray.at(hit.t);
                            const Rgb le = area_light_emission(light, hit.ng, -ray.d);
                            const float w = emission_weight(
                                area_light_pdf(light, prev_p, p, hit.ng, hit.primitive, ray.time) *
                                scene_.light_sampler.pmf(prev_p, obj.area_light));
                            add_emission(beta * le * (w * transmittance), obj.area_light);
                            emission_taken = true;
                        }
                    } else if (scene_.environment >= 0) {
                        const Light& env = scene_.lights[scene_.environment];
                        const float w =
                            emission_weight(environment_pdf(env, ray.d) *
                                            scene_.light_sampler.pmf(prev_p, scene_.environment));
                        add_emission(beta * environment_radiance(env, ray.d) * (w * transmittance),
                                     scene_.environment);
                        emission_taken = true;
                    }
                    // Equiangular sampling's share of the light scattered along the segment;
                    // the collision below takes distance sampling's.
                    // On the camera's segment only: that is where a halo is seen directly, and
                    // the extra light sample costs more than it saves deeper in the path
                    // (bench/RESULTS.md, "Equiangular sampling").
                    aimed = depth == 0 && depth + 1 <= settings.max_depth;
                    if (aimed) {
                        const Medium& m = media.medium(eq.medium);
                        equiangular_light(eq, ray.time, m.g, m.albedo, cs, tracking, depth + 1,
                                          beta, sampler, stats, out);
                    }
                }
                for (;;) {
                    ev = media.delta_track(ray, tmin, tmax, ignored_media, rng, ts,
                                           chromatic ? &spectral : nullptr,
                                           emissive ? &gathered : nullptr);
                    if (emissive) flush_emission();
                    if (chromatic) apply_spectral();
                    if (!ev.collided) break;
                    const int c = scene_.medium_caster[ev.medium];
                    // Alpha counts what the camera meets, skipped or not: the skipped half of the
                    // paths is reweighted in the layers, not in the main image's coverage.
                    if (depth == 0) result.alpha = 1;
                    if (!is_fresh(c) || !meet_caster(c, ray, cone_width, ev.t)) break;
                    tmin = ev.t;
                }
            }
            if (ev.collided) {
                if (depth == 0) result.alpha = 1;
                record_met(scene_.medium_caster[ev.medium]);
                on_vertex(scene_.medium_catcher[ev.medium], scene_.medium_caster[ev.medium]);
                const Medium& m = media.medium(ev.medium);
                const Vec3 p = ray.at(ev.t);
                const Rgb beta_event = beta;
                beta *= media.albedo_at(ev.medium, ray, ev.t);
                // A deferred caster's skip branch resumes tracking from the collision.
                auto skip_after_light = [&] {
                    if (deferred < 0 || !choose_after_light(beta_event)) return false;
                    resume_t = ev.t;
                    return true;
                };
                if (depth + 1 > settings.max_depth || is_black(beta)) {
                    if (skip_after_light()) continue;
                    break;
                }
                ++depth;
                const Vec3 wo = -ray.d;
                const float g = m.g;
                direct_light(
                    p, Vec3(0.0f), ray.time, cs, tracking, depth, beta, sampler, stats,
                    [&](const Vec3& wi) { return Rgb(henyey_greenstein(dot(wo, wi), g)); },
                    [&](const Vec3& wi) { return henyey_greenstein(dot(wo, wi), g); }, out,
                    aimed && eq.medium == ev.medium ? &eq : nullptr, ev.t);
                if (skip_after_light()) {
                    --depth;
                    continue;
                }
                float pdf;
                const Vec3 wi = sample_henyey_greenstein(wo, g, sampler.get2d(), &pdf);
                // f / pdf = 1 for the phase function: beta is unchanged.
                specular = false;
                prev_pdf = pdf;
                prev_p = p;
                ray = {p, wi, ray.time};
                cone_width += cone_spread * ev.t;
                cone_spread += 0.25f;
            } else if (!found) {
                if (scene_.environment >= 0 && !emission_taken) {
                    const Light& env = scene_.lights[scene_.environment];
                    const Rgb le = environment_radiance(env, ray.d);
                    const float w =
                        emission_weight(environment_pdf(env, ray.d) *
                                        scene_.light_sampler.pmf(prev_p, scene_.environment));
                    add_emission(beta * le * w, scene_.environment);
                }
                break;
            } else {
                const SceneObject& obj = scene_.objects[hit.object];
                const Vec3 p = ray.at(hit.t);
                const float cone_at_hit = cone_width + cone_spread * hit.t;
                if (depth == 0 && !obj.visible_to_camera) {
                    // Hidden from the camera: the camera ray goes on as if it were not there.
                    ray.o = p + ray.d * (1e-4f * std::max(1.0f, max_component(max(p, -p))));
                    cone_width = cone_at_hit;
                    continue;
                }
                if (depth == 0) result.alpha = 1;
                // Pass through: not a bounce, and MIS still refers to the last real vertex.
                Ray through = ray;
                through.o = p + ray.d * (1e-4f * std::max(1.0f, max_component(max(p, -p))));
                if (is_fresh(obj.caster) && meet_caster(obj.caster, through, cone_at_hit, 0.0f)) {
                    ray = through;
                    cone_width = cone_at_hit;
                    continue;
                }
                const Rgb beta_event = beta;
                auto skip_after_light = [&] {
                    if (deferred < 0 || !choose_after_light(beta_event)) return false;
                    ray = through;
                    cone_width = cone_at_hit;
                    return true;
                };
                if (depth == 0) result.alpha = 1;
                record_met(obj.caster);
                on_vertex(obj.catcher, obj.caster);
                // Textured inputs are read into a copy: the BSDF code sees plain numbers.
                const std::vector<TextureBinding>& textures =
                    scene_.material_textures[obj.material];
                Material textured;
                ShadingPoint sp;
                Vec3 tangent_normal(0, 0, 1);
                if (!textures.empty()) {
                    textured = scene_.materials[obj.material];
                    sp = shading_point(obj, hit, p, cone_at_hit, ray.time);
                    apply_textures(textures, scene_.textures, sp.tex, &textured, &tangent_normal);
                }
                const Material& mat = textures.empty() ? scene_.materials[obj.material] : textured;
                const Vec3 wo_world = -ray.d;
                const Vec3 n = hit.ng;
                if (obj.area_light >= 0 && !emission_taken) {
                    const Light& light = scene_.lights[obj.area_light];
                    const Rgb le = area_light_emission(light, n, wo_world);
                    if (!is_black(le)) {
                        const float w = emission_weight(
                            area_light_pdf(light, prev_p, p, n, hit.primitive, ray.time) *
                            scene_.light_sampler.pmf(prev_p, obj.area_light));
                        add_emission(beta * le * w, obj.area_light);
                    }
                }
                if (obj.area_light < 0 && !is_black(mat.emission) &&
                    (mat.two_sided || dot(n, wo_world) > 0)) {
                    // A textured emission is no light to sample (scene.cpp): paths gather it alone.
                    add_emission(beta * mat.emission, -1);
                }
                if (mat.type == MaterialType::Emission || depth + 1 > settings.max_depth) {
                    if (skip_after_light()) continue;
                    break; // emitters absorb
                }
                ++depth;
                // Shading frame: the interpolated normal when the mesh has one.
                Vec3 ns = n;
                if (obj.mesh && !obj.mesh->normals.empty()) {
                    const uint32_t* idx = &obj.mesh->indices[3 * hit.primitive];
                    const float w0 = 1 - hit.u - hit.v;
                    Vec3 n0 = obj.mesh->normals[idx[0]], n1 = obj.mesh->normals[idx[1]],
                         n2 = obj.mesh->normals[idx[2]];
                    if (obj.mesh->deforms()) {
                        // Where the deforming mesh is at the path's time.
                        n0 = normalize(obj.mesh->normal_at(idx[0], ray.time));
                        n1 = normalize(obj.mesh->normal_at(idx[1], ray.time));
                        n2 = normalize(obj.mesh->normal_at(idx[2], ray.time));
                    }
                    if (hit.instance >= 0) {
                        // Each corner's normal placed as a mesh written out would have it, then
                        // interpolated: instances shade as the same objects written out.
                        const Mat4& m = obj.instances[size_t(hit.instance)];
                        n0 = normalize(Motion::normal(m, n0)),
                        n1 = normalize(Motion::normal(m, n1));
                        n2 = normalize(Motion::normal(m, n2));
                    }
                    ns = n0 * w0 + n1 * hit.u + n2 * hit.v;
                    if (obj.motion.moves()) ns = Motion::normal(obj.motion.at(ray.time), ns);
                    ns = normalize(ns);
                    if (dot(ns, n) < 0) ns = -ns;
                }
                if (tangent_normal.z < 1) ns = bend_normal(ns, n, sp, tangent_normal);
                const Frame frame(ns);
                const Vec3 wo = frame.to_local(wo_world);
                // One rule for light and BSDF sampling (docs/estimator.md §7): a direction counts
                // only where the geometric and the shading normal agree on its side (reflection or
                // transmission). Applied to one strategy alone, the two would estimate different
                // integrals near terminators of smooth-shaded meshes and MIS would converge to
                // neither; applied to both, shading normals never leak light through the surface.
                const float cos_wo_geometric = dot(wo_world, n);
                auto sides_agree = [&](const Vec3& wi_world, const Vec3& wi_local) {
                    const float g = dot(wi_world, n) * cos_wo_geometric;
                    return g != 0 && (g > 0) == (wi_local.z * wo.z > 0);
                };
                if (!bsdf_is_delta(mat)) {
                    direct_light(
                        p, n, ray.time, cs, tracking, depth, beta, sampler, stats,
                        [&](const Vec3& wi) {
                            const Vec3 l = frame.to_local(wi);
                            if (!sides_agree(wi, l)) return Rgb(0.0f);
                            return bsdf_eval(mat, wo, l) * std::fabs(l.z);
                        },
                        [&](const Vec3& wi) { return bsdf_pdf(mat, wo, frame.to_local(wi)); }, out);
                }
                if (skip_after_light()) {
                    --depth;
                    continue;
                }
                const float u_lobe = sampler.get1d();
                BsdfSample bs;
                if (!bsdf_sample(mat, wo, u_lobe, sampler.get2d(), &bs)) break;
                const Vec3 wi = frame.to_world(bs.wi);
                if (!sides_agree(wi, bs.wi)) break;
                beta *= bs.weight;
                specular = bs.delta;
                prev_pdf = bs.pdf;
                prev_p = p;
                ray = {offset_origin(p, n, wi), wi, ray.time};
                cone_width = cone_at_hit;
                if (!bs.delta)
                    cone_spread += mat.type == MaterialType::Diffuse ? 0.25f : 0.5f * mat.roughness;
            }
            if (is_black(beta)) break;
            // Russian roulette on the throughput, after a few events.
            if (depth >= settings.rr_depth) {
                // On the physical throughput: the skip/interact weights (2x each at p = 1/2) must
                // not keep paths alive longer than in a standard render.
                // Only paths whose throughput fell below rr_threshold are at risk, and survivors
                // carry the threshold (a weight window's lower bound): in dense smoke of albedo
                // 0.9, killing a tenth of the paths at every event once past rr_depth made the
                // multiple scattering twice as noisy (bench/RESULTS.md). A floor of 2 % still
                // bounds bright paths' length.
                const float q = std::max(0.02f, 1 - max_component(beta) /
                                                        (choice_weight * settings.rr_threshold));
                if (rng.uniform() < q) break;
                beta /= 1 - q;
            }
        }
        if (num_branches == 0) break;
        const Branch& b = branches[--num_branches];
        ray = b.ray;
        beta = b.beta;
        r = b.r;
        depth = b.depth;
        specular = b.specular;
        prev_pdf = b.prev_pdf;
        cone_width = b.cone_width;
        cone_spread = b.cone_spread;
        choice_weight = b.choice_weight;
        resume_t = b.resume_t;
        prev_p = b.prev_p;
        cs = b.cs;
        ignored_media = b.ignored_media;
        spectral = b.spectral;
        sampler.set_dimension(b.dimension);
    }
    stats.density_lookups += ts.density_lookups;
    if (excluded)
        out.erase(std::remove_if(out.begin() + mark, out.end(),
                                 [&](const LayerContribution& c) { return c.mask & excluded; }),
                  out.end());
    for (size_t i = first; i < out.size(); ++i)
        if (out[i].mask == 0) result.radiance += out[i].value;
    return result;
}

} // namespace umbra
