#pragma once
#include <cstdint>
#include <memory>

#include "core/geometry/accel.h"
#include "core/media/medium.h"

namespace umbra {

// Constant extinction inside a transformed box [-1,1]^3.
class HomogeneousBoxMedium final : public Medium {
public:
    HomogeneousBoxMedium(float sigma_t, const Transform& object_to_world);
    void march(const Ray& ray, float tmin, float tmax, MajorantVisitor& visitor) const override;
    float sigma_t(const Vec3&, float) const override { return sigma_t_; }
    bool homogeneous() const override { return true; }
    Bounds3 world_bounds() const override { return bounds_; }

private:
    float sigma_t_;
    Transform world_to_object_;
    Bounds3 bounds_;
};

// Constant extinction inside a closed triangle mesh (world space). Inside is decided by the parity
// of boundary crossings along the ray, so the mesh's winding does not matter, only closedness.
class HomogeneousMeshMedium final : public Medium {
public:
    HomogeneousMeshMedium(float sigma_t, TriangleMesh mesh);
    void march(const Ray& ray, float tmin, float tmax, MajorantVisitor& visitor) const override;
    float sigma_t(const Vec3&, float) const override { return sigma_t_; }
    bool homogeneous() const override { return true; }
    Bounds3 world_bounds() const override { return bounds_; }

private:
    float sigma_t_;
    uint64_t id_; // unique per process: keys the per-thread crossing cache (never an address)
    std::unique_ptr<TriangleMesh> mesh_;
    std::unique_ptr<Accel> accel_;
    Bounds3 bounds_;
};

// Number of edges not shared by exactly two triangles (0 for a closed, manifold mesh). Vertices
// are welded by position first so that seams with duplicated vertices still count as closed.
size_t count_open_edges(const TriangleMesh& mesh);

} // namespace umbra
