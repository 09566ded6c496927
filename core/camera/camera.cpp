#include "core/camera/camera.h"

#include <cmath>

#include "core/sampling/warp.h"

namespace umbra {

Ray Camera::generate_ray(float film_x, float film_y, Vec2 lens_u) const {
    const float tan_half = std::tan(0.5f * fov_y_degrees * kPi / 180.0f);
    const float aspect = float(width) / float(height);
    // Right-handed camera looking down +Z with +Y up: screen x grows to the right, so the camera
    // frame's +X (from look_at's cross(up, dir)) points to the image's left; flip it.
    const float sx = -(2 * film_x / float(width) - 1) * tan_half * aspect;
    const float sy = (1 - 2 * film_y / float(height)) * tan_half;
    Vec3 o(0.0f);
    Vec3 d = normalize(Vec3(sx, sy, 1));
    if (lens_radius > 0) {
        const Vec2 l = sample_uniform_disk(lens_u);
        const Vec3 lens(l.x * lens_radius, l.y * lens_radius, 0);
        const Vec3 focus = d * (focus_distance / d.z);
        o = lens;
        d = normalize(focus - lens);
    }
    return {camera_to_world.point(o), normalize(camera_to_world.vector(d))};
}

} // namespace umbra
