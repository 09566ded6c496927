#pragma once
// Participating media. A medium is an object of its own (not a surface property): it occupies a
// region of space given by its bounds, and rays find where they are inside it geometrically, so
// overlapping media and media crossing surfaces need no inside/outside bookkeeping on the path.
#include <vector>

#include "core/math/vec3.h"

namespace umbra {

// A stretch [t0, t1] of a ray inside a medium on which sigma_t <= sigma_major.
struct MajorantSegment {
    float t0, t1, sigma_major;
};

class Medium {
public:
    virtual ~Medium() = default;
    // Appends, in increasing t and without overlaps, the segments of (tmin, tmax) where the ray is
    // inside the medium, each with a majorant. Segments with a zero majorant are left out.
    virtual void majorants(const Ray& ray, float tmin, float tmax,
                           std::vector<MajorantSegment>& out) const = 0;
    // Extinction at a point inside the medium (world space). Thread-safe.
    virtual float sigma_t(const Vec3& p) const = 0;
    // True if sigma_t is constant wherever the medium is: transmittance is then exact.
    virtual bool homogeneous() const = 0;
    virtual Bounds3 world_bounds() const = 0;

    Rgb albedo{1.0f}; // sigma_s / sigma_t
    float g = 0;      // Henyey-Greenstein asymmetry
};

} // namespace umbra
