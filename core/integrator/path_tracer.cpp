#include "core/integrator/path_tracer.h"

#include <cmath>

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

PathTracer::PathTracer(const Scene& scene) : scene_(scene) {}

float PathTracer::transmittance(const Vec3& p, const Vec3& d, float dist, Pcg32& rng,
                                RenderStats& stats) const {
    const Ray ray{p, d};
    const float tmax = std::isinf(dist) ? kInfinity : dist * (1 - 1e-4f);
    ++stats.shadow_rays;
    if (scene_.accel->occluded(ray, 0.0f, tmax)) return 0;
    const MediumSet& ms = *scene_.medium_set;
    if (ms.size() == 0) return 1;
    const float seg = std::isinf(dist) ? 1e30f : tmax;
    const uint64_t touched = ms.overlapping(ray, seg);
    float tr = 1;
    TrackingStats ts;
    for (size_t m = 0; m < ms.size() && tr > 0; ++m)
        if (touched >> m & 1) tr *= ms.transmittance(int(m), ray, seg, rng, ts);
    stats.density_lookups += ts.density_lookups;
    return tr;
}

template <class F, class P>
Rgb PathTracer::direct_light(const Vec3& p, const Vec3& offset_n, Sampler& sampler,
                             RenderStats& stats, const F& f, const P& pdf) const {
    const float u_light = sampler.get1d();
    const Vec2 u = sampler.get2d();
    const size_t n = scene_.lights.size();
    const size_t li = std::min(size_t(u_light * float(n)), n - 1);
    const Light& light = scene_.lights[li];
    LightSample ls;
    if (!sample_light(light, p, u, &ls) || ls.pdf <= 0) return Rgb(0.0f);
    const Rgb fv = f(ls.wi);
    if (is_black(fv)) return Rgb(0.0f);
    const Vec3 origin = is_black(offset_n) ? p : offset_origin(p, offset_n, ls.wi);
    const float dist = std::isinf(ls.dist) ? kInfinity : length(p + ls.wi * ls.dist - origin);
    const float tr = transmittance(origin, ls.wi, dist, sampler.rng(), stats);
    if (tr <= 0) return Rgb(0.0f);
    const float light_pdf = ls.pdf * light_select_pmf();
    const float w = light.is_delta() ? 1.0f : power_heuristic(light_pdf, pdf(ls.wi));
    return fv * ls.li * (tr * w / light_pdf);
}

PathResult PathTracer::trace(Ray ray, Sampler& sampler, RenderStats& stats) const {
    const RenderSettings& settings = scene_.settings;
    const MediumSet& media = *scene_.medium_set;
    PathResult result;
    Rgb L(0.0f), beta(1.0f);
    int depth = 0;        // real scattering events so far
    bool specular = true; // last event was a delta lobe (or the camera): no MIS on emission
    float prev_pdf = 0;   // solid-angle pdf of the direction that produced `ray`
    Vec3 prev_p = ray.o;
    Pcg32& rng = sampler.rng();
    TrackingStats ts;

    for (;;) {
        SurfaceHit hit;
        ++stats.rays;
        const bool found = scene_.accel->intersect(ray, 0.0f, kInfinity, &hit);
        const float tmax = found ? hit.t : 1e30f;

        const MediumEvent ev =
            media.size() ? media.delta_track(ray, tmax, 0, rng, ts) : MediumEvent{};
        if (ev.collided) {
            if (depth == 0) result.alpha = 1;
            const Medium& m = media.medium(ev.medium);
            const Vec3 p = ray.at(ev.t);
            beta *= m.albedo;
            if (++depth > settings.max_depth || is_black(beta)) break;
            const Vec3 wo = -ray.d;
            const float g = m.g;
            L += beta * direct_light(
                            p, Vec3(0.0f), sampler, stats,
                            [&](const Vec3& wi) { return Rgb(henyey_greenstein(dot(wo, wi), g)); },
                            [&](const Vec3& wi) { return henyey_greenstein(dot(wo, wi), g); });
            float pdf;
            const Vec3 wi = sample_henyey_greenstein(wo, g, sampler.get2d(), &pdf);
            // f / pdf = 1 for the phase function: beta is unchanged.
            specular = false;
            prev_pdf = pdf;
            prev_p = p;
            ray = {p, wi};
        } else if (!found) {
            if (scene_.environment >= 0) {
                const Light& env = scene_.lights[scene_.environment];
                const Rgb le = environment_radiance(env, ray.d);
                const float w = specular ? 1.0f
                                         : power_heuristic(prev_pdf, environment_pdf(env, ray.d) *
                                                                         light_select_pmf());
                L += beta * le * w;
            }
            break;
        } else {
            if (depth == 0) result.alpha = 1;
            const SceneObject& obj = scene_.objects[hit.object];
            const Material& mat = scene_.materials[obj.material];
            const Vec3 p = ray.at(hit.t);
            const Vec3 wo_world = -ray.d;
            Vec3 n = hit.ng;
            if (obj.area_light >= 0) {
                const Light& light = scene_.lights[obj.area_light];
                const Rgb le = area_light_emission(light, n, wo_world);
                if (!is_black(le)) {
                    const float w =
                        specular ? 1.0f
                                 : power_heuristic(prev_pdf, area_light_pdf(light, prev_p, p, n) *
                                                                 light_select_pmf());
                    L += beta * le * w;
                }
            }
            if (mat.type == MaterialType::Emission) break; // emitters absorb
            if (++depth > settings.max_depth) break;
            // Shading frame: the interpolated normal when the mesh has one.
            Vec3 ns = n;
            if (obj.mesh && !obj.mesh->normals.empty()) {
                const uint32_t* idx = &obj.mesh->indices[3 * hit.primitive];
                const float w0 = 1 - hit.u - hit.v;
                ns = normalize(obj.mesh->normals[idx[0]] * w0 + obj.mesh->normals[idx[1]] * hit.u +
                               obj.mesh->normals[idx[2]] * hit.v);
                if (dot(ns, n) < 0) ns = -ns;
            }
            const Frame frame(ns);
            const Vec3 wo = frame.to_local(wo_world);
            if (!bsdf_is_delta(mat)) {
                L += beta *
                     direct_light(
                         p, n, sampler, stats,
                         [&](const Vec3& wi) {
                             // Reject light through the geometric surface: shading
                             // normals must not leak light from behind.
                             if (dot(wi, n) * dot(wo_world, n) <= 0 &&
                                 mat.type != MaterialType::Dielectric)
                                 return Rgb(0.0f);
                             const Vec3 l = frame.to_local(wi);
                             return bsdf_eval(mat, wo, l) * std::fabs(l.z);
                         },
                         [&](const Vec3& wi) { return bsdf_pdf(mat, wo, frame.to_local(wi)); });
            }
            const float u_lobe = sampler.get1d();
            BsdfSample bs;
            if (!bsdf_sample(mat, wo, u_lobe, sampler.get2d(), &bs)) break;
            const Vec3 wi = frame.to_world(bs.wi);
            beta *= bs.weight;
            specular = bs.delta;
            prev_pdf = bs.pdf;
            prev_p = p;
            ray = {offset_origin(p, n, wi), wi};
        }
        if (is_black(beta)) break;
        // Russian roulette on the throughput, after a few events.
        if (depth >= settings.rr_depth) {
            const float q = std::max(0.05f, 1 - max_component(beta));
            if (rng.uniform() < q) break;
            beta /= 1 - q;
        }
    }
    stats.density_lookups += ts.density_lookups;
    result.radiance = L;
    return result;
}

} // namespace umbra
