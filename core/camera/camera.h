#pragma once
#include <vector>

#include "core/math/motion.h"
#include "core/math/transform.h"

namespace umbra {

// Where the camera is and how it sees, at one motion step.
struct CameraPose {
    Transform camera_to_world;
    float fov_y_degrees = 40;
    float lens_radius = 0;
    float focus_distance = 1;
};

// Perspective camera with an optional thin lens. Film coordinates are pixels, (0,0) at the top
// left of the full image; the crop window selects which pixels are rendered, not the projection.
struct Camera {
    Transform camera_to_world; // camera looks along +Z, +Y up
    float fov_y_degrees = 40;
    float lens_radius = 0;
    float focus_distance = 1;
    int width = 256, height = 256;
    int crop_x0 = 0, crop_y0 = 0, crop_x1 = 256, crop_y1 = 256; // [x0,x1) x [y0,y1)
    // Motion within the shutter: the pose at each motion step (empty: still, as above). Between
    // steps the camera-to-world matrix is interpolated entry by entry, as objects' are, and the
    // lens values linearly.
    std::vector<CameraPose> motion;

    // The ray through film point (film_x, film_y) at shutter position `time`.
    Ray generate_ray(float film_x, float film_y, Vec2 lens_u, float time = 0) const;
    // A new resolution renders the full frame: the crop window is reset.
    void set_resolution(int w, int h) {
        width = w, height = h;
        crop_x0 = crop_y0 = 0, crop_x1 = w, crop_y1 = h;
    }
};

} // namespace umbra
