#include "core/scene/surface_coverage.h"

#include <cstring>

#include "core/scene/shading_point.h"
#include "core/scene/scene.h"

namespace umbra {
namespace {

uint64_t mix(uint64_t h, uint64_t v) {
    // splitmix64's finaliser over a running combination.
    h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    h ^= h >> 30;
    h *= 0xbf58476d1ce4e5b9ull;
    h ^= h >> 27;
    h *= 0x94d049bb133111ebull;
    return h ^ (h >> 31);
}

uint64_t bits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
}

float uniform_of(const Ray& ray, const SurfaceHit& hit) {
    uint64_t h = mix(0, uint64_t(hit.primitive) << 32 | uint32_t(hit.object));
    for (float f : {ray.o.x, ray.o.y, ray.o.z, ray.d.x, ray.d.y, ray.d.z, hit.t})
        h = mix(h, bits(f));
    return float(h >> 40) * (1.0f / 16777216.0f);
}

} // namespace

bool needs_coverage(const Scene& scene, int object) {
    const SceneObject& o = scene.objects[size_t(object)];
    if (o.kind != ObjectKind::Surface) return false;
    return scene.materials[size_t(o.material)].alpha < 1 ||
           has_input(scene.material_textures[size_t(o.material)], MaterialInput::Alpha);
}

float MaterialCoverage::alpha_at(const Ray& ray, const SurfaceHit& hit) const {
    const SceneObject& o = scene_.objects[size_t(object_)];
    const float alpha = scene_.materials[size_t(o.material)].alpha;
    const auto& bindings = scene_.material_textures[size_t(o.material)];
    if (!has_input(bindings, MaterialInput::Alpha)) return alpha;
    SurfaceHit h = hit;
    h.ng = Vec3(0, 0, 1);
    const ShadingPoint sp = shading_point(o, h, ray.at(hit.t), 0, ray.time);
    return texture_alpha(bindings, scene_.textures, sp.tex, alpha);
}

bool MaterialCoverage::covered(const Ray& ray, const SurfaceHit& hit) const {
    const float a = alpha_at(ray, hit);
    if (a >= 1) return true;
    if (a <= 0) return false;
    return uniform_of(ray, hit) < a;
}

} // namespace umbra
