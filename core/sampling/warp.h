#pragma once
// Mappings from the unit square to directions and points, with their densities.
#include <cmath>

#include "core/math/vec3.h"

namespace umbra {

inline Vec3 sample_cosine_hemisphere(Vec2 u) {
    // Concentric disk mapping (Shirley-Chiu), then lift to the hemisphere (Malley).
    const float ox = 2 * u.x - 1, oy = 2 * u.y - 1;
    float r = 0, phi = 0;
    if (ox != 0 || oy != 0) {
        if (std::fabs(ox) > std::fabs(oy)) {
            r = ox;
            phi = (kPi / 4) * (oy / ox);
        } else {
            r = oy;
            phi = kPi / 2 - (kPi / 4) * (ox / oy);
        }
    }
    const float x = r * std::cos(phi), y = r * std::sin(phi);
    return {x, y, std::sqrt(std::max(0.0f, 1 - x * x - y * y))};
}
inline float cosine_hemisphere_pdf(float cos_theta) {
    return std::max(cos_theta, 0.0f) * kInvPi;
}

inline Vec3 sample_uniform_sphere(Vec2 u) {
    const float z = 1 - 2 * u.x, r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

inline Vec2 sample_uniform_disk(Vec2 u) {
    const float r = std::sqrt(u.x), phi = 2 * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi)};
}

// Barycentrics uniformly distributed over a triangle.
inline Vec2 sample_uniform_triangle(Vec2 u) {
    const float su = std::sqrt(u.x);
    return {1 - su, u.y * su};
}

// Henyey-Greenstein phase function evaluated at dot(wo, wi) (see the convention below).
inline float henyey_greenstein(float cos_theta, float g) {
    const float denom = 1 + g * g + 2 * g * cos_theta;
    return kInv4Pi * (1 - g * g) / (denom * std::sqrt(std::max(denom, 1e-12f)));
}

// Convention (as pbrt-v4): wo and wi both point away from the scattering point, so the angle
// between the propagation directions has cosine -dot(wo, wi); evaluate with dot(wo, wi).
// Samples wi for light leaving along wo; the pdf equals the phase value.
inline Vec3 sample_henyey_greenstein(const Vec3& wo, float g, Vec2 u, float* pdf) {
    float mu; // cosine between the incoming propagation direction (-wi) and wo
    if (std::fabs(g) < 1e-3f)
        mu = 1 - 2 * u.x;
    else {
        const float sq = (1 - g * g) / (1 - g + 2 * g * u.x);
        mu = std::clamp((1 + g * g - sq * sq) / (2 * g), -1.0f, 1.0f);
    }
    const float sin_theta = std::sqrt(std::max(0.0f, 1 - mu * mu));
    const float phi = 2 * kPi * u.y;
    const Vec3 d_in =
        Frame(wo).to_world({sin_theta * std::cos(phi), sin_theta * std::sin(phi), mu});
    *pdf = henyey_greenstein(-mu, g);
    return -d_in;
}

inline float power_heuristic(float a, float b) {
    const float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0f;
}

} // namespace umbra
