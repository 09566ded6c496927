#pragma once
// Motion within the shutter (docs/scene-format.md, "Motion blur"). Whatever moves is sampled at
// evenly spaced times over the shutter, its motion steps; between two steps it is interpolated
// linearly, matrix entry by matrix entry, as Embree interpolates its own time steps, so the
// geometry Embree intersects and the geometry shaded agree exactly. Time is a ray's shutter
// position u in [0, 1]: 0 when the shutter opens, 1 when it closes.
#include <algorithm>
#include <vector>

#include "core/math/transform.h"

namespace umbra {

// The shutter in frames relative to the frame: [-0.25, 0.25] is open for half a frame, centred
// on it. open == close is an instant, the frame itself when both are 0.
struct Shutter {
    float open = 0, close = 0;
    bool is_open() const { return close > open; }
    // Time in frames relative to the frame at shutter position u.
    float frame_offset(float u) const { return open + (close - open) * u; }
};

// An object's motion over the shutter: step k maps the object as built for the frame to where
// it is at shutter position k / (steps - 1). Empty: it does not move.
struct Motion {
    std::vector<Mat4> steps;
    bool moves() const { return !steps.empty(); }

    // The affine map at shutter position u, interpolated between the neighbouring steps.
    Mat4 at(float u) const;
    static Vec3 point(const Mat4& m, const Vec3& p) { return transform_point(m, p); }
    static Vec3 vector(const Mat4& m, const Vec3& v) { return transform_vector(m, v); }
    // Normals transform by the inverse transpose; its cofactor matrix is the same up to a
    // positive scale (for maps that keep orientation), so no inversion is needed. Not unit.
    static Vec3 normal(const Mat4& m, const Vec3& n);
    // The inverse of an affine map (its 3x3 part by cofactors, then the translation): float and
    // branch-free for the per-ray uses; invert() in transform.h is the careful one for loading.
    static Mat4 inverse(const Mat4& m);

    // Builds the motion of an object whose transform at step k is `at_step[k]`, relative to
    // `frame` (its transform as built for the frame). Returns a motion with no steps when every
    // step equals the frame's transform (within float rounding): the object stands still.
    static Motion relative(const std::vector<Transform>& at_step, const Transform& frame);
};

// The step segment and the weight of the later step at shutter position u, for `steps` steps.
inline void motion_segment(float u, size_t steps, size_t* i, float* f) {
    const float x = std::min(std::max(u, 0.0f), 1.0f) * float(steps - 1);
    size_t k = size_t(x);
    if (k >= steps - 1) k = steps - 2;
    *i = k;
    *f = x - float(k);
}

} // namespace umbra
