#pragma once
// Directions uniformly distributed over the solid angle a triangle subtends (Arvo, "Stratified
// sampling of spherical triangles", SIGGRAPH 1995). A point close to a large area light sees it
// under a large solid angle that sampling by area covers badly: the density by area, d^2 /
// (cos A), is far from uniform in direction there, and the estimate's variance follows.
// Computed in double: the warp subtracts nearly equal angles for small triangles, which is
// also why callers fall back to area sampling below kMinSphericalTriangle.
#include "core/math/vec3.h"

namespace umbra {

// Solid angles between which sampling by solid angle is used: below, the float arithmetic of
// the warp is unreliable and area sampling is as good (the triangle is small or far); above,
// the triangle fills nearly a hemisphere around a point on or next to its plane.
constexpr double kMinSphericalTriangle = 3e-4, kMaxSphericalTriangle = 6.22;

// The solid angle of triangle (a, b, c) seen from p (0 when p is in its plane).
double spherical_triangle_area(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// A unit direction from p, uniform over the triangle's solid angle, from u in [0, 1)^2; the
// solid angle itself in *area. Returns false if the triangle is degenerate as seen from p.
bool sample_spherical_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec2 u,
                               Vec3* dir, double* area);

} // namespace umbra
