#include "core/camera/camera.h"

#include <cmath>

#include "core/sampling/warp.h"

namespace umbra {

Ray Camera::generate_ray(float film_x, float film_y, Vec2 lens_u, float time) const {
    Mat4 to_world = camera_to_world.matrix();
    float fov = fov_y_degrees, lens_r = lens_radius, focus = focus_distance;
    if (!motion.empty()) {
        size_t i;
        float f;
        motion_segment(time, motion.size(), &i, &f);
        const CameraPose &a = motion[i], &b = motion[i + 1];
        for (int k = 0; k < 16; ++k)
            to_world.m[k] =
                a.camera_to_world.matrix().m[k] * (1 - f) + b.camera_to_world.matrix().m[k] * f;
        fov = a.fov_y_degrees * (1 - f) + b.fov_y_degrees * f;
        lens_r = a.lens_radius * (1 - f) + b.lens_radius * f;
        focus = a.focus_distance * (1 - f) + b.focus_distance * f;
    }
    const float tan_half = std::tan(0.5f * fov * kPi / 180.0f);
    const float aspect = float(width) / float(height);
    // Right-handed camera looking down +Z with +Y up: screen x grows to the right, so the camera
    // frame's +X (from look_at's cross(up, dir)) points to the image's left; flip it.
    const float sx = -(2 * film_x / float(width) - 1) * tan_half * aspect;
    const float sy = (1 - 2 * film_y / float(height)) * tan_half;
    Vec3 o(0.0f);
    Vec3 d = normalize(Vec3(sx, sy, 1));
    if (lens_r > 0) {
        const Vec2 l = sample_uniform_disk(lens_u);
        const Vec3 lens(l.x * lens_r, l.y * lens_r, 0);
        const Vec3 focus_point = d * (focus / d.z);
        o = lens;
        d = normalize(focus_point - lens);
    }
    return {Motion::point(to_world, o), normalize(Motion::vector(to_world, d)), time};
}

} // namespace umbra
