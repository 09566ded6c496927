#pragma once
// The standard volumetric path tracer (SPEC §3): next-event estimation with multiple importance
// sampling, delta tracking for the path, ratio tracking for shadow rays, Russian roulette and a
// maximum depth counted in real scattering events.
#include "core/film/tile.h"
#include "core/sampling/sampler.h"
#include "core/scene/scene.h"

namespace umbra {

struct PathResult {
    Rgb radiance;
    float alpha = 0; // 1 if the camera ray met a surface or a medium collision
};

class PathTracer {
public:
    explicit PathTracer(const Scene& scene);
    PathResult trace(Ray ray, Sampler& sampler, RenderStats& stats) const;

private:
    // Light arriving at p from one light chosen at random, weighted against BSDF/phase sampling.
    // `f` evaluates the scattering function (times |cos| for surfaces) for a direction, `pdf` its
    // sampling density.
    template <class F, class P>
    Rgb direct_light(const Vec3& p, const Vec3& offset_n, Sampler& sampler, RenderStats& stats,
                     const F& f, const P& pdf) const;
    // Transmittance between p and p + d * dist: 0 if a surface is in the way, else the product of
    // every medium's transmittance.
    float transmittance(const Vec3& p, const Vec3& d, float dist, Pcg32& rng,
                        RenderStats& stats) const;
    float light_select_pmf() const { return 1.0f / float(scene_.lights.size()); }

    const Scene& scene_;
};

} // namespace umbra
