#pragma once
// Heterogeneous medium from an OpenVDB float grid. OpenVDB's headers stay in vdb_medium.cpp.
#include <memory>
#include <string>

#include "core/math/transform.h"
#include "core/media/medium.h"

namespace umbra {

class VdbMedium final : public Medium {
public:
    // Throws std::runtime_error naming the file and the problem (missing file, no such grid, not
    // a float grid, non-linear transform, non-zero background).
    VdbMedium(const std::string& path, const std::string& grid_name, float density_scale,
              const Transform& object_to_world);
    ~VdbMedium() override;
    void march(const Ray& ray, float tmin, float tmax, MajorantVisitor& visitor) const override;
    float sigma_t(const Vec3& p) const override;
    bool homogeneous() const override { return false; }
    Bounds3 world_bounds() const override;
    // Statistics for tests and benchmarks.
    size_t active_voxels() const;
    float max_density() const;
    size_t memory_bytes() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace umbra
