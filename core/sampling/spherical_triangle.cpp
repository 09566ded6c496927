#include "core/sampling/spherical_triangle.h"

#include <algorithm>
#include <cmath>

namespace umbra {
namespace {

struct D3 {
    double x, y, z;
};
D3 operator+(D3 a, D3 b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
D3 operator-(D3 a, D3 b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
D3 operator*(D3 a, double s) {
    return {a.x * s, a.y * s, a.z * s};
}
double dot(D3 a, D3 b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
D3 cross(D3 a, D3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
bool normalize(D3* a) {
    const double l = std::sqrt(dot(*a, *a));
    if (!(l > 1e-300)) return false;
    *a = *a * (1 / l);
    return true;
}
D3 from(const Vec3& v) {
    return {v.x, v.y, v.z};
}

// The vertices as unit vectors from p; false if one coincides with p.
bool directions(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, D3 v[3]) {
    v[0] = from(a) - from(p), v[1] = from(b) - from(p), v[2] = from(c) - from(p);
    return normalize(&v[0]) && normalize(&v[1]) && normalize(&v[2]);
}

// The interior angle at vertex `at` between the great arcs to `to1` and `to2`: the angle
// between the normals of the two arcs' planes.
bool corner_angle(D3 at, D3 to1, D3 to2, double* angle) {
    D3 n1 = cross(at, to1), n2 = cross(at, to2);
    if (!normalize(&n1) || !normalize(&n2)) return false;
    *angle = std::acos(std::clamp(dot(n1, n2), -1.0, 1.0));
    return true;
}

// The solid angle by Van Oosterom and Strackee's formula: accurate for small triangles too.
double solid_angle(const D3 v[3]) {
    const double num = std::fabs(dot(v[0], cross(v[1], v[2])));
    if (!(num > 1e-12)) return 0; // p in the triangle's plane: seen edge-on
    const double den = 1 + dot(v[0], v[1]) + dot(v[1], v[2]) + dot(v[2], v[0]);
    double omega = 2 * std::atan2(num, den);
    return omega < 0 ? omega + 4 * M_PI : omega;
}

} // namespace

double spherical_triangle_area(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    D3 v[3];
    if (!directions(p, a, b, c, v)) return 0;
    return solid_angle(v);
}

bool sample_spherical_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec2 u,
                               Vec3* dir, double* area) {
    D3 v[3];
    if (!directions(p, a, b, c, v)) return false;
    const D3 A = v[0], B = v[1], C = v[2];
    double alpha, beta, gamma;
    if (!corner_angle(A, B, C, &alpha) || !corner_angle(B, C, A, &beta) ||
        !corner_angle(C, A, B, &gamma))
        return false;
    // The warp works with the angle sum's area (the sub-triangle of area u.x * omega below is
    // built from the same angles); the density reported is spherical_triangle_area()'s, the
    // one a caller evaluating the density of a direction computes.
    const double omega = alpha + beta + gamma - M_PI;
    if (!(omega > 0)) return false;
    *area = solid_angle(v);
    // The sub-triangle A B C' of area u.x * omega: C' on the arc from A to C.
    const double sub = u.x * omega;
    const double s = std::sin(sub - alpha), t = std::cos(sub - alpha);
    const double cos_alpha = std::cos(alpha), sin_alpha = std::sin(alpha);
    const double uu = t - cos_alpha, vv = s + sin_alpha * dot(A, B);
    const double den = (vv * s + uu * t) * sin_alpha;
    if (den == 0) return false;
    const double q = std::clamp(((vv * t - uu * s) * cos_alpha - vv) / den, -1.0, 1.0);
    D3 ca = C - A * dot(C, A);
    if (!normalize(&ca)) return false;
    const D3 c1 = A * q + ca * std::sqrt(std::max(0.0, 1 - q * q));
    // Then a point on the arc from B to C', uniform in the cosine to B.
    const double z = 1 - u.y * (1 - dot(c1, B));
    D3 cb = c1 - B * dot(c1, B);
    D3 d = B;
    if (normalize(&cb)) d = B * z + cb * std::sqrt(std::max(0.0, 1 - z * z));
    if (!normalize(&d)) return false;
    *dir = Vec3(float(d.x), float(d.y), float(d.z));
    return true;
}

} // namespace umbra
