#pragma once
// Ray queries through Embree 3. Embree's headers stay inside accel.cpp; callers see only this.
#include <cstdint>
#include <memory>

#include "core/geometry/mesh.h"

namespace umbra {

struct SurfaceHit {
    float t = kInfinity;
    int object = -1;        // index into Scene::objects
    uint32_t primitive = 0; // triangle index within the object's mesh
    Vec3 ng;                // unit geometric normal, world space
    float u = 0, v = 0;     // barycentrics (triangles)
};

class Accel {
public:
    Accel();
    ~Accel();
    Accel(const Accel&) = delete;
    Accel& operator=(const Accel&) = delete;

    // The mesh must outlive the Accel (Embree shares its buffers).
    void add_mesh(const TriangleMesh& mesh, int object);
    void add_sphere(const Sphere& sphere, int object);
    void commit();

    // Closest hit with t in (tmin, tmax).
    bool intersect(const Ray& ray, float tmin, float tmax, SurfaceHit* hit) const;
    // Any hit with t in (tmin, tmax).
    bool occluded(const Ray& ray, float tmin, float tmax) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace umbra
