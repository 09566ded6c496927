#pragma once
// Ray queries through Embree 3. Embree's headers stay inside accel.cpp; callers see only this.
#include <cstdint>
#include <memory>
#include <vector>

#include "core/geometry/curves.h"
#include "core/geometry/mesh.h"
#include "core/math/motion.h"

struct RTCGeometryTy; // Embree's geometry handle, declared here only for the private helper

namespace umbra {

struct SurfaceHit {
    float t = kInfinity;
    int object = -1;        // index into Scene::objects
    uint32_t primitive = 0; // triangle index within the object's mesh
    Vec3 ng;                // unit geometric normal, world space
    float u = 0, v = 0;     // barycentrics (triangles); along the segment, across (curves)
    int instance = -1;      // which instance of an instanced object, or -1
};

// A ray's crossing of a surface: where, and whether it met the front (counter-clockwise) side.
struct Crossing {
    float t;
    bool front;
    bool operator<(const Crossing& o) const { return t < o.t; }
};

// Decides, at a candidate hit, whether a partly covered surface (alpha < 1, a cut-out texture)
// is there for this ray. Ray queries call it before anything else, so camera paths and shadow
// rays see the same holes.
class SurfaceCoverage {
public:
    virtual ~SurfaceCoverage() = default;
    // `hit` has t, object, primitive and barycentrics (no normal).
    virtual bool covered(const Ray& ray, const SurfaceHit& hit) const = 0;
};

class Accel {
public:
    // `robust`: Embree's watertight traversal (no ray slips between two triangles through their
    // shared edge), for meshes whose crossings are counted, like medium boundaries.
    explicit Accel(bool robust = false);
    ~Accel();
    Accel(const Accel&) = delete;
    Accel& operator=(const Accel&) = delete;

    // The mesh must outlive the Accel. `caster` (an index < 32, or -1) marks shadow casters:
    // queries can then pass through chosen casters in one traversal (Embree filter functions)
    // instead of being restarted at every caster surface.
    // `coverage` (owned by the caller, outliving the Accel) makes the surface partly there.
    // `motion` (outliving the Accel; null or not moving: still) moves the surface within the
    // shutter: Embree gets one copy of its vertices per motion step and rays meet it where it
    // is at their time.
    void add_mesh(const TriangleMesh& mesh, int object, int caster = -1,
                  const SurfaceCoverage* coverage = nullptr, const Motion* motion = nullptr);
    // Instanced geometry: built once in its own space and placed by each of `instances` (world
    // from object; they outlive the Accel), as Embree instances. Hits report the instance; the
    // caster and coverage are the prototype's, so every instance casts as one object. No motion.
    void add_instanced_mesh(const TriangleMesh& mesh, const std::vector<Mat4>& instances,
                            int object, int caster = -1, const SurfaceCoverage* coverage = nullptr);
    // Curves (round tubes or flat ribbons), placed as they are or by `instances` (non-empty).
    void add_curves(const CurveSet& curves, int object, int caster = -1,
                    const std::vector<Mat4>* instances = nullptr);
    void add_sphere(const Sphere& sphere, int object, int caster = -1,
                    const SurfaceCoverage* coverage = nullptr, const Motion* motion = nullptr);
    void commit();
    // The committed scene's bounds (empty without geometry).
    Bounds3 bounds() const;

    // Closest hit with t in (tmin, tmax), ignoring casters whose bit is set in `pass_through`.
    bool intersect(const Ray& ray, float tmin, float tmax, SurfaceHit* hit,
                   uint32_t pass_through = 0) const;
    // Any hit with t in (tmin, tmax) other than casters in `pass_through`; the casters passed
    // through on the way are OR-ed into `*crossed` (complete only when nothing blocks).
    bool occluded(const Ray& ray, float tmin, float tmax, uint32_t pass_through = 0,
                  uint32_t* crossed = nullptr) const;

    // Every surface crossing with t in (tmin, tmax), sorted by t, in one traversal; triangles
    // met at the same t (a ray through a shared edge or vertex) are each reported. Needs an
    // Accel built with `robust`.
    void all_crossings(const Ray& ray, float tmin, float tmax, std::vector<Crossing>& out) const;

private:
    // Attaches a built geometry (RTCGeometry, kept out of this header) as it is or instanced.
    void place(::RTCGeometryTy* proto, const std::vector<Mat4>* instances, int object, int caster,
               const SurfaceCoverage* coverage, const TriangleMesh* mesh, const CurveSet* curves);
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace umbra
