#pragma once
// The volumetric path tracer (docs/estimator.md): next-event estimation with multiple importance
// sampling, delta tracking for the path, ratio tracking for shadow rays, Russian roulette and a
// maximum depth counted in real scattering events; with shadow casters, the generalised
// shadow-layer estimator of docs/estimator.md renders the main image and every shadow layer at
// once.
#include "core/film/layer_layout.h"
#include "core/film/tile.h"
#include "core/integrator/layer_contribution.h"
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
    // The angle a pixel subtends at the camera: the camera ray cone's spread, which sizes the
    // texture footprint (shading_point.h).
    float pixel_spread_ = 0;
    // Per-path caster state (docs/estimator.md §2), as bit masks over caster indices; FRESH is
    // neither.
    struct CasterState {
        uint32_t skipped = 0, interacted = 0;
        // Casters the path scattered on before its first catcher vertex: they stay FRESH for the
        // layers, but the scattered AOVs count the path as having interacted with them.
        uint32_t met = 0;
    };
    // What a shadow ray learnt: the factor common to every layer, and the loss factors of FRESH
    // casters (docs/estimator.md §3): `zero` holds those with a_c = 0, `partial` those with 0 < a_c
    // < 1.
    struct ShadowResult {
        static constexpr int kMaxPartials = 16;
        Rgb common{1.0f};
        uint32_t zero = 0;
        int num_partial = 0;
        int partial_caster[kMaxPartials];
        Rgb partial_alpha[kMaxPartials]; // per channel: chromatic media attenuate by colour
    };

    // A camera-path segment inside exactly one homogeneous grey medium that no caster owns:
    // where equiangular sampling of the light (docs/estimator.md §3.0) joins distance sampling.
    // [a, b]: the stretch of the ray inside the medium, from where tracking starts.
    struct EquiangularSegment {
        int medium = -1; // -1: none
        Vec3 o, d;       // the ray
        float a = 0, b = 0, sigma_t = 0;
    };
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
    // One equiangular sample of the light scattered along `seg` (next-event only: the path goes
    // on by distance sampling), weighted by MIS against distance sampling's next-event estimate.
    void equiangular_light(const EquiangularSegment& seg, float time, float g, const Rgb& albedo,
                           const CasterState& cs, bool tracking, int depth, const Rgb& beta,
                           Sampler& sampler, RenderStats& stats, ContributionList& out) const;
    // The same toward light `picked`, chosen with probability pmf0, with its samples u and u_t.
    void equiangular_light_from(int picked, float pmf0, const Vec2& u, float u_t,
                                const EquiangularSegment& seg, float time, float g,
                                const Rgb& albedo, const CasterState& cs, bool tracking, int depth,
                                const Rgb& beta, Sampler& sampler, RenderStats& stats,
                                ContributionList& out) const;

    template <class F, class P>
    // `tracking`: false before the first catcher vertex (casters are then ordinary objects).
    // `time`: the path's shutter position, which every ray of the path shares. `eq`: the
    // equiangular segment the collision at p (distance `t` along it) lies on, or null.
    void direct_light(const Vec3& p, const Vec3& offset_n, float time, const CasterState& cs,
                      bool tracking, int depth, const Rgb& beta, Sampler& sampler,
                      RenderStats& stats, const F& f, const P& pdf, ContributionList& out,
                      const EquiangularSegment* eq = nullptr, float t = 0) const;
    // Next-event estimation toward light `picked`, chosen with probability select_pmf, with the
    // light's sample u.
    template <class F, class P>
    void direct_light_from(int picked, float select_pmf, const Vec2& u, const Vec3& p,
                           const Vec3& offset_n, float time, const CasterState& cs, bool tracking,
                           int depth, const Rgb& beta, Sampler& sampler, RenderStats& stats,
                           const F& f, const P& pdf, ContributionList& out,
                           const EquiangularSegment* eq, float t) const;
    // Traces the shadow segment from p along d for dist (infinity: to a distant light).
    void shadow_ray(const Vec3& p, const Vec3& d, float dist, float time, const CasterState& cs,
                    Pcg32& rng, RenderStats& stats, ShadowResult* r) const;
    // Splits `value` over the layers M | s for every subset s of the partial casters
    // (docs/estimator.md §4).
    void distribute(const Rgb& value, uint32_t m, uint32_t interacted, int split,
                    const ShadowResult& sr, ContributionList& out) const;
    // Closest surface hit, passing through skipped solid casters.
    bool intersect(const Ray& ray, uint32_t skipped, RenderStats& stats, SurfaceHit* hit) const;

    const Scene& scene_;
    int num_casters_;
    uint64_t caster_media_ = 0; // media that are casters
    // Caster index -> its media bits (an instanced medium has several; 0 for solids).
    uint64_t caster_media_of_[32] = {};
};

} // namespace umbra
