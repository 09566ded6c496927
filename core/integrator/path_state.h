#pragma once
// The path as data (docs/estimator.md; docs/architecture.md, "A path's steps"): what one camera
// path carries from event to event, pushed and popped whole when a caster splits it, and the
// requests its steps make of light sampling.
#include <cstdint>

#include "core/integrator/layer_contribution.h"
#include "core/math/transform.h"
#include "core/media/tracking.h"
#include "core/sampling/sampler.h"

namespace umbra {

struct RenderStats;

// Per-path caster state (docs/estimator.md §2), as bit masks over caster indices; FRESH is
// neither.
struct CasterState {
    uint32_t skipped = 0, interacted = 0;
    // Casters the path scattered on before its first catcher vertex: they stay FRESH for the
    // layers, but the scattered AOVs count the path as having interacted with them.
    uint32_t met = 0;
};

// Everything a path carries between events. A caster's skip branch (docs/estimator.md §2.2,
// "split") is a copy of it, traced after the path it left.
struct PathState {
    Ray ray;
    Rgb beta{1.0f};       // the throughput
    Rgb r{1.0f};          // spectral MIS: the path's pdfs under each channel as hero (§2.1)
    int depth = 0;        // real scattering events so far; skipped events do not count
    bool specular = true; // the last event was a delta lobe (or the camera): no MIS on emission
    float prev_pdf = 0;   // solid-angle pdf of the direction that produced `ray`
    Vec3 prev_p;          // where that direction left from
    // The path's ray cone (Amanatides' cones): its width at ray.o and its spread angle. It only
    // sizes texture footprints: a glossy or diffuse bounce widens it, so indirect rays read
    // coarse mip levels, as production renderers do.
    float cone_width = 0, cone_spread = 0;
    float choice_weight = 1; // the product of the 1/p and 1/(1-p) factors in beta
    float resume_t = 0;      // a medium event's branch: delta tracking resumes from here
    CasterState cs;
    uint64_t ignored_media = 0; // media of skipped casters
    SpectralTrack spectral;
    uint32_t dimension = 0; // a branch: the sampler dimension it resumes from
};

// What a sample's steps write to and draw from.
struct PathContext {
    Sampler& sampler;
    RenderStats& stats;
    ContributionList& out;
};

// A camera-path segment inside exactly one homogeneous grey medium that no caster owns: where
// equiangular sampling of the light (docs/estimator.md §3.0) joins distance sampling. [a, b]:
// the stretch of the ray inside the medium, from where tracking starts.
struct EquiangularSegment {
    int medium = -1; // -1: none
    Vec3 o, d;       // the ray
    float a = 0, b = 0, sigma_t = 0;
};

// A next-event estimate asked for at a vertex (docs/estimator.md §3).
struct LightRequest {
    Vec3 p;
    Vec3 offset_n; // the surface's normal, to offset shadow rays by; 0 in a medium
    float time;    // the path's shutter position, which every ray of the path shares
    CasterState cs;
    bool tracking; // false before the first catcher vertex: casters are ordinary objects
    int depth;     // the vertex's scattering events, for the direct/indirect split
    Rgb beta;
    // The equiangular segment a medium collision lies on (distance t along it), or null.
    const EquiangularSegment* eq = nullptr;
    float t = 0;
};

// The scattering at a vertex as next-event estimation sees it: f(wi), the BSDF times the cosine
// at a surface or the phase function in a medium, and the density with which the path itself
// would sample wi (for MIS).
class Scattering {
public:
    virtual Rgb f(const Vec3& wi) const = 0;
    virtual float pdf(const Vec3& wi) const = 0;

protected:
    ~Scattering() = default;
};

// What a shadow ray learnt: the factor common to every layer, and the loss factors of FRESH
// casters (docs/estimator.md §3): `zero` holds those with a_c = 0, `partial` those with
// 0 < a_c < 1.
struct ShadowResult {
    static constexpr int kMaxPartials = 16;
    Rgb common{1.0f};
    uint32_t zero = 0;
    int num_partial = 0;
    int partial_caster[kMaxPartials];
    Rgb partial_alpha[kMaxPartials]; // per channel: chromatic media attenuate by colour
};

} // namespace umbra
