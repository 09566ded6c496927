#pragma once
// Affine transforms as 4x4 row-major matrices, with their inverse kept alongside so that normals
// and world-to-object mappings never need a fresh inversion in the hot path.
#include <array>

#include "core/math/vec3.h"

namespace umbra {

struct Mat4 {
    std::array<float, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    float operator()(int r, int c) const { return m[r * 4 + c]; }
    float& operator()(int r, int c) { return m[r * 4 + c]; }
};
Mat4 operator*(const Mat4& a, const Mat4& b);
// Returns false if the matrix is singular.
bool invert(const Mat4& a, Mat4& out);

// The affine map `m` applied to a point and to a vector (the last row is taken as 0 0 0 1).
Vec3 transform_point(const Mat4& m, const Vec3& p);
Vec3 transform_vector(const Mat4& m, const Vec3& v);
// The affine map's mean stretch: the cube root of |det| of its linear part (exactly the factor
// of a uniform scale), for lengths that have no direction (a curve's radius, a footprint).
float mean_scale(const Mat4& m);

class Transform {
public:
    Transform() = default;
    // Throws std::invalid_argument for a singular matrix.
    explicit Transform(const Mat4& m);

    static Transform translate(const Vec3& t);
    static Transform scale(const Vec3& s);
    static Transform rotate(float degrees, const Vec3& axis);
    // Camera-style look-at: maps local +Z to (target - eye), local +Y towards up.
    static Transform look_at(const Vec3& eye, const Vec3& target, const Vec3& up);

    Vec3 point(const Vec3& p) const;
    Vec3 vector(const Vec3& v) const;
    Vec3 normal(const Vec3& n) const; // transforms by the inverse transpose
    Transform inverse() const;
    const Mat4& matrix() const { return m_; }
    // Applies `this` after `first`: (a * b)(p) = a(b(p)).
    friend Transform operator*(const Transform& a, const Transform& b);
    // True if the linear part is a rotation times one uniform scale (spheres stay spheres).
    bool is_similarity(float* uniform_scale) const;

private:
    Mat4 m_, inv_;
};

} // namespace umbra
