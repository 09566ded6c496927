#pragma once
// What a textured material needs at a surface hit: the texture coordinates, the footprint of
// the path's ray cone in texture units (which picks the mip level), and the surface's tangent
// along +u for normal maps.
#include "core/geometry/accel.h"
#include "core/scene/scene.h"

namespace umbra {

struct ShadingPoint {
    TexturePoint tex;
    Vec3 dpdu, dpdv; // world-space derivatives of the position along u and v (unnormalised)
};

// `width` is the ray cone's width at the hit in world units; `time` the ray's shutter position
// (a moving object is looked up where it was built, and its tangents moved along).
ShadingPoint shading_point(const SceneObject& obj, const SurfaceHit& hit, const Vec3& p,
                           float width, float time = 0);

// The shading normal `ns` bent by a tangent-space normal `tn` (z along ns, x along +u); `ns`
// itself if the result would face away from the geometric normal `ng`.
Vec3 bend_normal(const Vec3& ns, const Vec3& ng, const ShadingPoint& sp, const Vec3& tn);

} // namespace umbra
