#pragma once
// Participating media. A medium is an object of its own (not a surface property): it occupies a
// region of space given by its bounds, and rays find where they are inside it geometrically, so
// overlapping media and media crossing surfaces need no inside/outside bookkeeping on the path.
#include <vector>

#include "core/math/vec3.h"

namespace umbra {

// A stretch [t0, t1] of a ray inside a medium on which sigma_minor <= sigma_t <= sigma_major.
// The minorant is the control extinction of residual ratio tracking and decomposition tracking
// (tracking.cpp): known without a lookup, exact for homogeneous media, 0 where nothing is known.
struct MajorantSegment {
    float t0, t1, sigma_major;
    float sigma_minor = 0;
};

// Receives majorant segments in increasing t; returns false to stop the march early (a free
// flight ended, a transmittance estimate reached zero), which saves walking the rest of the ray.
class MajorantVisitor {
public:
    virtual bool visit(const MajorantSegment& segment) = 0;

protected:
    ~MajorantVisitor() = default;
};

template <class F> class MajorantLambda final : public MajorantVisitor {
public:
    explicit MajorantLambda(F f) : f_(std::move(f)) {}
    bool visit(const MajorantSegment& s) override { return f_(s); }

private:
    F f_;
};

class Medium {
public:
    virtual ~Medium() = default;
    // Visits, in increasing t and without overlaps, the segments of (tmin, tmax) where the ray is
    // inside the medium, each with a majorant and a minorant. Segments with a zero majorant are
    // left out.
    virtual void march(const Ray& ray, float tmin, float tmax, MajorantVisitor& visitor) const = 0;
    // All segments at once (see march).
    void majorants(const Ray& ray, float tmin, float tmax,
                   std::vector<MajorantSegment>& out) const {
        MajorantLambda collect([&](const MajorantSegment& s) {
            out.push_back(s);
            return true;
        });
        march(ray, tmin, tmax, collect);
    }
    // Extinction at a point inside the medium (world space) at shutter position `time`
    // (core/math/motion.h; only a velocity-blurred medium looks at it). Thread-safe.
    virtual float sigma_t(const Vec3& p, float time) const = 0;
    // True if sigma_t is constant wherever the medium is: transmittance is then exact.
    virtual bool homogeneous() const = 0;
    virtual Bounds3 world_bounds() const = 0;

    // Scattering albedo sigma_s / sigma_t at p: the constant `albedo`, or a colour grid.
    virtual Rgb albedo_at(const Vec3&, float /*time*/) const { return albedo; }
    // Emitted radiance per unit length at p (Cycles' convention: not multiplied by density, so
    // flame without smoke glows). Zero unless `emissive`.
    virtual Rgb emission_at(const Vec3&, float /*time*/) const { return Rgb(0.0f); }

    Rgb albedo{1.0f}; // sigma_s / sigma_t
    float g = 0;      // Henyey-Greenstein asymmetry
    // Extinction per colour channel is sigma_t(p) * chroma: sigma_t is the largest channel's,
    // chroma has a largest channel of 1. Grey media (chroma 1) take tracking's scalar path.
    Rgb chroma{1.0f};
    bool emissive = false;
    bool chromatic() const { return chroma.x != 1 || chroma.y != 1 || chroma.z != 1; }
};

} // namespace umbra
