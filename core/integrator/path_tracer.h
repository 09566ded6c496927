#pragma once
// The volumetric path tracer (docs/estimator.md): next-event estimation with multiple importance
// sampling, delta tracking for the path, ratio tracking for shadow rays, Russian roulette and a
// maximum depth counted in real scattering events; with shadow casters, the generalised
// shadow-layer estimator of docs/estimator.md renders the main image and every shadow layer at
// once. The path's steps are in path_tracer.cpp (docs/architecture.md, "A path's steps"), its
// light sampling in next_event.cpp.
#include "core/film/layer_layout.h"
#include "core/film/tile.h"
#include "core/integrator/layer_contribution.h"
#include "core/integrator/path_state.h"
#include "core/sampling/sampler.h"
#include "core/scene/scene.h"

namespace umbra {

struct PathResult {
    Rgb radiance;    // main image only
    float alpha = 0; // 1 if the camera ray met a surface or a medium collision
};

class PathTracer {
public:
    explicit PathTracer(const Scene& scene);
    // Appends the sample's contributions to `out` (mask 0 is the main image).
    PathResult trace(Ray ray, Sampler& sampler, RenderStats& stats, ContributionList& out) const;

private:
    class Walk; // one sample's path and its caster branches (path_tracer.cpp)

    // ---- light sampling (next_event.cpp) ------------------------------------------------
    // The segment of `ray` over (tmin, tmax) that equiangular sampling applies to, if any.
    EquiangularSegment equiangular_segment(const Ray& ray, float tmin, float tmax,
                                           uint64_t ignored_media, bool tracking) const;
    // The caster bit of a light's emitter (0 if no caster emits it); false if that caster is
    // SKIPPED: its light is gone for the path (docs/estimator.md §3.1).
    bool emitter_caster(const Light& light, const CasterState& cs, uint32_t* emitter) const;
    // True for the lights that equiangular sampling aims at: those with a point to aim at whose
    // sampling does not depend on where it is seen from (point, spot, area by area).
    bool aims_at(const Light& light) const;
    // The density, per unit of t, with which equiangular sampling of `seg` toward the light
    // point y picks t; 0 if y is on the ray's line.
    static float equiangular_pdf(const EquiangularSegment& seg, const Vec3& y, float t);
    // One equiangular sample of the light scattered along `seg` by a medium of phase g and
    // albedo (next-event only: the path goes on by distance sampling), weighted by MIS against
    // distance sampling's next-event estimate. `req.p` is unused: the point is drawn on `seg`.
    void equiangular_light(const EquiangularSegment& seg, float g, const Rgb& albedo,
                           const LightRequest& req, PathContext& ctx) const;
    // The same toward light `picked`, chosen with probability pmf0, with its samples u and u_t.
    struct EquiangularPick {
        int light;
        float pmf;
        Vec2 u;
        float u_t;
    };
    void equiangular_light_from(const EquiangularPick& pick, const EquiangularSegment& seg, float g,
                                const Rgb& albedo, const LightRequest& req, PathContext& ctx) const;
    // Next-event estimation at req.p toward the light the light sampler picks (or each light in
    // turn), weighted by MIS against the path's own sampling of `scattering`.
    void direct_light(const LightRequest& req, const Scattering& scattering,
                      PathContext& ctx) const;
    // The same toward light `picked`, chosen with probability select_pmf, with its sample u.
    void direct_light_from(int picked, float select_pmf, const Vec2& u, const LightRequest& req,
                           const Scattering& scattering, PathContext& ctx) const;
    // Traces the shadow segment from p along d for dist (infinity: to a distant light).
    void shadow_ray(const Ray& ray, float dist, const CasterState& cs, PathContext& ctx,
                    ShadowResult* r) const;
    // Splits `value` over the layers M | s for every subset s of the partial casters
    // (docs/estimator.md §4).
    void distribute(const Rgb& value, uint32_t m, uint32_t interacted, int split,
                    const ShadowResult& sr, ContributionList& out) const;

    // Closest surface hit, passing through skipped solid casters.
    bool intersect(const Ray& ray, uint32_t skipped, RenderStats& stats, SurfaceHit* hit) const;

    const Scene& scene_;
    int num_casters_;
    // The angle a pixel subtends at the camera: the camera ray cone's spread, which sizes the
    // texture footprint (shading_point.h).
    float pixel_spread_ = 0;
    uint64_t caster_media_ = 0; // media that are casters
    // Caster index -> its media bits (an instanced medium has several; 0 for solids).
    uint64_t caster_media_of_[32] = {};
};

} // namespace umbra
