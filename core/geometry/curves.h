#pragma once
// Curves for grass and hair: polylines with a radius at every point, intersected by Embree as
// round tubes or as flat ribbons that face the ray (docs/scene-format.md, "Curves").
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/math/transform.h"

namespace umbra {

enum class CurveStyle { Round, Flat };

struct CurveSet {
    struct Point {
        Vec3 p;
        float radius;
    };
    CurveStyle style = CurveStyle::Round;
    std::vector<Point> points;
    // Per segment: the index of its first point (the second follows it), and where it starts
    // along its curve (0 at the root, 1 at the tip) and how much of the curve it spans, so that
    // texture coordinates run root to tip.
    std::vector<uint32_t> segment_start;
    std::vector<float> segment_u0, segment_du;
    size_t curve_count = 0;
    size_t segment_count() const { return segment_start.size(); }
    // Moves the points; radii scale by the cube root of the linear part's determinant (the
    // transform's mean stretch: a uniform scale scales them exactly).
    void transform(const Transform& t);
    Bounds3 bounds() const;
};

// Parses the "umbra-curves 1" text format (one polyline per line: x y z radius, at least two
// points, radius > 0). Throws std::runtime_error "NAME:LINE: problem".
CurveSet parse_curves(std::string_view text, const std::string& name, CurveStyle style);
CurveSet load_curves_file(const std::string& path, CurveStyle style);

} // namespace umbra
