#pragma once
// Heterogeneous medium from an OpenVDB float grid. OpenVDB's headers stay in vdb_medium.cpp.
#include <memory>
#include <string>

#include "core/math/motion.h"
#include "core/math/transform.h"
#include "core/media/medium.h"

namespace umbra {

// Grids beside the density in the same file that make the medium glow or colour its scattering,
// as Blender's Principled Volume reads a fluid cache's flame, temperature and color grids.
struct VdbExtraGrids {
    std::string emission; // scalar: emitted radiance per unit length = emission_scale * value
    Rgb emission_scale{1.0f};
    std::string temperature; // scalar: Kelvin = temperature_scale * value + temperature_offset
    float temperature_scale = 1, temperature_offset = 0;
    float blackbody_intensity = 1; // 1 is physical (blackbody.h)
    Rgb blackbody_tint{1.0f};
    std::string color;                // vec3: scattering albedo, times the medium's albedo
    bool color_premultiplied = false; // stored as colour * density (mantaflow): divided back
    // Eulerian motion blur (docs/scene-format.md, "Motion blur"): every grid is read at the
    // point advected back by the sample's time, p - v(p) * velocity_scale * seconds, where v is
    // this vec3 grid in the file's own world units per second and seconds = frame offset / fps.
    // velocity_scale multiplies each of the velocity's components (the file's axes): an
    // exporter that stretches the grid per axis (a non-uniformly scaled fluid domain) undoes
    // the stretch per axis.
    std::string velocity;
    Vec3 velocity_scale{1, 1, 1};
    Shutter shutter; // frames relative to the frame
    float fps = 24;
};

class VdbMedium final : public Medium {
public:
    // Throws std::runtime_error naming the file and the problem (missing file, no such grid, not
    // a float grid, non-linear transform, non-zero background).
    VdbMedium(const std::string& path, const std::string& grid_name, float density_scale,
              const Transform& object_to_world, const VdbExtraGrids& extra = {});
    Rgb albedo_at(const Vec3& p, float time) const override;
    Rgb emission_at(const Vec3& p, float time) const override;
    ~VdbMedium() override;
    void march(const Ray& ray, float tmin, float tmax, MajorantVisitor& visitor) const override;
    float sigma_t(const Vec3& p, float time) const override;
    bool homogeneous() const override { return false; }
    Bounds3 world_bounds() const override;
    // Majorants in bricks where voxels are, whatever the bounding box (tests: the sparse store
    // against the dense one on the same grid). Takes effect for media loaded afterwards.
    static void force_sparse_majorants(bool on);
    // Empty-space skipping in the majorant walk (on by default; off only to compare against).
    // Takes effect for media loaded afterwards.
    static void skip_empty_space(bool on);
    // A dense copy of a small grid's values for lookups (on by default; off to compare against
    // the tree). Takes effect for media loaded afterwards.
    static void dense_density(bool on);
    // Statistics for tests and benchmarks.
    size_t active_voxels() const;
    float max_density() const;
    size_t memory_bytes() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace umbra
