#pragma once
#include <cstdint>
#include <vector>

#include "core/math/vec3.h"

namespace umbra {

// One piece of radiance a path adds to the layer of caster set `mask` (0: the main image). A
// sample's contributions are collected first and committed only if all are finite.
struct LayerContribution {
    uint32_t mask;
    Rgb value;
    uint32_t interacted = 0; // casters the path had interacted with (scattered AOVs)
    int split = 0;           // layer split (per light, direct/indirect), see Scene::split_of
};
using ContributionList = std::vector<LayerContribution>;

} // namespace umbra
