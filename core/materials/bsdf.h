#pragma once
// BSDF evaluation and sampling in a local shading frame where the normal is +Z.
// All directions point away from the surface. Values returned by eval include no cosine.
#include "core/materials/material.h"

namespace umbra {

struct BsdfSample {
    Vec3 wi;
    Rgb weight;    // f * |cos| / pdf
    float pdf = 0; // solid-angle density (meaningless for delta lobes)
    bool delta = false;
};

bool bsdf_is_delta(const Material& m);
Rgb bsdf_eval(const Material& m, const Vec3& wo, const Vec3& wi);
float bsdf_pdf(const Material& m, const Vec3& wo, const Vec3& wi);
// Returns false if no direction was produced (absorbed, or a sample below the horizon).
bool bsdf_sample(const Material& m, const Vec3& wo, float u_lobe, Vec2 u, BsdfSample* out);

} // namespace umbra
