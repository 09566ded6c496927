#include "core/geometry/curves.h"

#include <cmath>
#include <stdexcept>

#include "core/io/number_lines.h"

namespace umbra {

void CurveSet::transform(const Transform& t) {
    const float s = mean_scale(t.matrix());
    for (Point& p : points) {
        p.p = t.point(p.p);
        p.radius *= s;
    }
}

Bounds3 CurveSet::bounds() const {
    Bounds3 b;
    for (const Point& p : points) {
        b.extend(p.p - Vec3(p.radius));
        b.extend(p.p + Vec3(p.radius));
    }
    return b;
}

CurveSet parse_curves(std::string_view text, const std::string& name, CurveStyle style) {
    CurveSet c;
    c.style = style;
    NumberLinesLimits limits;
    limits.max_numbers_per_line = 4 * 1024; // 1,024 points per curve
    read_number_lines(text, name, "umbra-curves", limits, [&](size_t, const std::vector<float>& v) {
        if (v.size() % 4 != 0 || v.size() < 8)
            throw std::invalid_argument("a curve is 'x y z radius' for each of at least 2 points; "
                                        "this line has " +
                                        std::to_string(v.size()) + " numbers");
        const size_t n = v.size() / 4;
        if (c.points.size() + n > (size_t(1) << 31))
            throw std::invalid_argument("too many curve points");
        const uint32_t first = uint32_t(c.points.size());
        float total = 0;
        std::vector<float> seg;
        for (size_t k = 0; k < n; ++k) {
            const float r = v[4 * k + 3];
            if (!(r > 0))
                throw std::invalid_argument("point " + std::to_string(k + 1) +
                                            ": the radius must be > 0");
            c.points.push_back({{v[4 * k], v[4 * k + 1], v[4 * k + 2]}, r});
            if (k > 0) {
                seg.push_back(length(c.points.back().p - c.points[first + k - 1].p));
                total += seg.back();
            }
        }
        float u = 0;
        for (size_t k = 0; k + 1 < n; ++k) {
            const float du = total > 0 ? seg[k] / total : 1.0f / float(n - 1);
            c.segment_start.push_back(first + uint32_t(k));
            c.segment_u0.push_back(u);
            c.segment_du.push_back(du);
            u += du;
        }
        ++c.curve_count;
    });
    if (c.curve_count == 0) throw std::runtime_error(name + ": no curves");
    return c;
}

CurveSet load_curves_file(const std::string& path, CurveStyle style) {
    // 1 GB of text is some 20 M points: larger sets belong in instances of a clump.
    return parse_curves(read_text_file(path, size_t(1) << 30), path, style);
}

} // namespace umbra
