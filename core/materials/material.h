#pragma once
// Surface materials. A tagged struct rather than a class hierarchy: the set is small and closed,
// and a switch keeps BSDF evaluation branch-predictable and allocation-free.
#include "core/math/vec3.h"

namespace umbra {

enum class MaterialType { Diffuse, Conductor, Dielectric, Emission };

struct Material {
    MaterialType type = MaterialType::Diffuse;
    Rgb albedo{0.8f};    // diffuse reflectance; tint of conductors without eta/k
    float roughness = 0; // conductor: perceptual roughness; 0 is a perfect mirror
    bool use_complex_ior = false;
    Rgb eta{1.0f}, k{0.0f};  // conductor complex index of refraction
    float ior = 1.5f;        // dielectric index of refraction
    Rgb transmittance{1.0f}; // dielectric tint
    Rgb emission{0.0f};      // radiance of an emitter (front side unless two-sided)
    bool two_sided = false;
};

} // namespace umbra
