#include "core/math/motion.h"

#include <algorithm>
#include <cmath>

namespace umbra {

Mat4 Motion::at(float u) const {
    size_t i;
    float f;
    motion_segment(u, steps.size(), &i, &f);
    Mat4 m;
    for (int k = 0; k < 16; ++k) m.m[k] = steps[i].m[k] + (steps[i + 1].m[k] - steps[i].m[k]) * f;
    return m;
}

Vec3 Motion::normal(const Mat4& m, const Vec3& n) {
    // Columns of the linear part; the cofactor matrix's rows are their pairwise cross products.
    const Vec3 c0(m(0, 0), m(1, 0), m(2, 0)), c1(m(0, 1), m(1, 1), m(2, 1)),
        c2(m(0, 2), m(1, 2), m(2, 2));
    return cross(c1, c2) * n.x + cross(c2, c0) * n.y + cross(c0, c1) * n.z;
}

Mat4 Motion::inverse(const Mat4& m) {
    const Vec3 c0(m(0, 0), m(1, 0), m(2, 0)), c1(m(0, 1), m(1, 1), m(2, 1)),
        c2(m(0, 2), m(1, 2), m(2, 2));
    const float inv_det = 1 / dot(c0, cross(c1, c2));
    const Vec3 rows[3] = {cross(c1, c2) * inv_det, cross(c2, c0) * inv_det,
                          cross(c0, c1) * inv_det};
    const Vec3 t(m(0, 3), m(1, 3), m(2, 3));
    Mat4 out;
    for (int r = 0; r < 3; ++r) {
        out(r, 0) = rows[r].x, out(r, 1) = rows[r].y, out(r, 2) = rows[r].z;
        out(r, 3) = -dot(rows[r], t);
    }
    return out;
}

Motion Motion::relative(const std::vector<Transform>& at_step, const Transform& frame) {
    Motion m;
    if (at_step.size() < 2) return m;
    const Transform to_frame = frame.inverse();
    bool moves = false;
    for (const Transform& t : at_step) {
        const Mat4 rel = (t * to_frame).matrix();
        // The identity up to rounding: inverting and multiplying back leaves ~1e-7 relative.
        float scale = 1;
        for (int k = 0; k < 12; ++k) scale = std::max(scale, std::fabs(t.matrix().m[k]));
        const Mat4 id;
        for (int k = 0; k < 12; ++k)
            if (std::fabs(rel.m[k] - id.m[k]) > 1e-6f * scale) moves = true;
        m.steps.push_back(rel);
    }
    if (!moves) m.steps.clear();
    return m;
}

} // namespace umbra
