#pragma once
// Light sources. Like materials, a closed set in a tagged struct.
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/math/motion.h"
#include "core/sampling/distribution.h"

namespace umbra {

enum class LightType { Point, Spot, Directional, Area, ConstantEnvironment, ImageEnvironment };

struct EnvironmentImage {
    int width = 0, height = 0;
    std::vector<Rgb> pixels; // row-major, row 0 at the top (+Y, the zenith)
    Distribution2D distribution;
};

struct Light {
    LightType type = LightType::Point;
    std::string name;
    Rgb intensity{1.0f};      // point/spot: radiant intensity (W/sr); directional: irradiance
    Rgb radiance{1.0f};       // constant environment; scale of an image environment
    Vec3 position;            // point, spot
    Vec3 direction{0, -1, 0}; // spot axis, directional propagation direction (unit)
    float cos_inner = 1, cos_outer = 0; // spot: full intensity inside, zero outside
    // Spot with Blender's falloff (Cycles 3.4): intensity times cos(theta) times a smoothstep
    // over the first `blender_smooth` of 1 - cos(theta) past the cone's edge cos_outer.
    bool blender_spot = false;
    float blender_smooth = 0;
    // Directional: the sun's apparent diameter, as tan of its half angle (0: a point sun).
    // Directions are spread uniformly over a disk of that radius around the axis, each carrying
    // the full irradiance, as Cycles does.
    float tan_half_angle = 0;
    // Area lights: an emissive object's mesh. A triangle is picked by area, then a point on it
    // uniformly by the solid angle it subtends where that is large (a point close to the
    // light), by area otherwise (render.area_light_sampling "area": always by area).
    int object = -1;
    const TriangleMesh* mesh = nullptr;
    Distribution1D triangles;
    float area = 0;
    Rgb emission{0.0f};
    bool two_sided = false;
    bool solid_angle_sampling = true;
    // A moving emitter (its object's rigid motion, or a deforming mesh's step vertices): the
    // triangle is picked by its area at the frame, and the point on it where the triangle is at
    // the path's time, with that time's density (area_light_pdf at the same time). Null: still.
    const Motion* motion = nullptr;
    bool moves() const { return (motion && motion->moves()) || (mesh && mesh->deforms()); }
    // Motion within the shutter (point, spot, directional): position and direction at each
    // motion step, interpolated linearly (directions renormalised). Empty: still.
    std::vector<Vec3> motion_position, motion_direction;
    // Image environment, with its orientation (world -> map).
    std::shared_ptr<const EnvironmentImage> image;
    Transform world_to_env;

    bool is_delta() const {
        return type == LightType::Point || type == LightType::Spot ||
               type == LightType::Directional;
    }
    bool is_environment() const {
        return type == LightType::ConstantEnvironment || type == LightType::ImageEnvironment;
    }
};

struct LightSample {
    Rgb li;         // incident radiance (or intensity/dist^2 for delta lights)
    Vec3 wi;        // unit direction from the shading point to the light
    float dist = 0; // distance to the sampled point (infinity for distant lights)
    float pdf = 0;  // solid-angle density (1 for delta lights)
};

// Samples incident light at p at shutter position `time`. Returns false when the sample carries
// nothing.
bool sample_light(const Light& light, const Vec3& p, Vec2 u, LightSample* out, float time = 0);
// Solid-angle density with which sample_light picks the point `hit` with normal `n` on triangle
// `triangle` of an area light, seen from p, at shutter position `time`.
float area_light_pdf(const Light& light, const Vec3& p, const Vec3& hit, const Vec3& n,
                     int triangle, float time = 0);
// Emitted radiance of an area light toward w (unit, pointing away from the light's surface).
Rgb area_light_emission(const Light& light, const Vec3& n, const Vec3& w);
// Environment radiance arriving along -dir, i.e. seen when looking in direction dir.
Rgb environment_radiance(const Light& light, const Vec3& dir);
float environment_pdf(const Light& light, const Vec3& dir);
// Builds the sampling table of an area light from its mesh.
void prepare_area_light(Light& light);
// Loads a lat-long environment image (any RGB(A) OpenEXR). Throws naming the file.
std::shared_ptr<EnvironmentImage> load_environment_exr(const std::string& path);

} // namespace umbra
