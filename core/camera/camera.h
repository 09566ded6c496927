#pragma once
#include "core/math/transform.h"

namespace umbra {

// Perspective camera with an optional thin lens. Film coordinates are pixels, (0,0) at the top
// left of the full image; the crop window selects which pixels are rendered, not the projection.
struct Camera {
    Transform camera_to_world; // camera looks along +Z, +Y up
    float fov_y_degrees = 40;
    float lens_radius = 0;
    float focus_distance = 1;
    int width = 256, height = 256;
    int crop_x0 = 0, crop_y0 = 0, crop_x1 = 256, crop_y1 = 256; // [x0,x1) x [y0,y1)

    Ray generate_ray(float film_x, float film_y, Vec2 lens_u) const;
    // A new resolution renders the full frame: the crop window is reset.
    void set_resolution(int w, int h) {
        width = w, height = h;
        crop_x0 = crop_y0 = 0, crop_x1 = w, crop_y1 = h;
    }
};

} // namespace umbra
