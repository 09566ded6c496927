#include "core/math/transform.h"

#include <cmath>
#include <stdexcept>

namespace umbra {

Mat4 operator*(const Mat4& a, const Mat4& b) {
    Mat4 r;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            float s = 0;
            for (int k = 0; k < 4; ++k) s += a(i, k) * b(k, j);
            r(i, j) = s;
        }
    return r;
}

bool invert(const Mat4& a, Mat4& out) {
    // Gauss-Jordan with partial pivoting, in double for well-conditioned results.
    double w[4][8];
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 8; ++j) w[i][j] = j < 4 ? a(i, j) : (j - 4 == i ? 1.0 : 0.0);
    for (int c = 0; c < 4; ++c) {
        int piv = c;
        for (int r = c + 1; r < 4; ++r)
            if (std::fabs(w[r][c]) > std::fabs(w[piv][c])) piv = r;
        if (std::fabs(w[piv][c]) < 1e-12) return false;
        if (piv != c)
            for (int j = 0; j < 8; ++j) std::swap(w[c][j], w[piv][j]);
        const double inv = 1.0 / w[c][c];
        for (int j = 0; j < 8; ++j) w[c][j] *= inv;
        for (int r = 0; r < 4; ++r) {
            if (r == c) continue;
            const double f = w[r][c];
            for (int j = 0; j < 8; ++j) w[r][j] -= f * w[c][j];
        }
    }
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) out(i, j) = static_cast<float>(w[i][j + 4]);
    return true;
}

Transform::Transform(const Mat4& m) : m_(m) {
    if (!invert(m, inv_)) throw std::invalid_argument("transform matrix is singular");
}

Transform Transform::translate(const Vec3& t) {
    Mat4 m;
    m(0, 3) = t.x, m(1, 3) = t.y, m(2, 3) = t.z;
    return Transform(m);
}

Transform Transform::scale(const Vec3& s) {
    Mat4 m;
    m(0, 0) = s.x, m(1, 1) = s.y, m(2, 2) = s.z;
    return Transform(m);
}

Transform Transform::rotate(float degrees, const Vec3& axis_in) {
    const Vec3 a = normalize(axis_in);
    const float th = degrees * kPi / 180.0f, s = std::sin(th), c = std::cos(th);
    Mat4 m;
    m(0, 0) = a.x * a.x + (1 - a.x * a.x) * c;
    m(0, 1) = a.x * a.y * (1 - c) - a.z * s;
    m(0, 2) = a.x * a.z * (1 - c) + a.y * s;
    m(1, 0) = a.x * a.y * (1 - c) + a.z * s;
    m(1, 1) = a.y * a.y + (1 - a.y * a.y) * c;
    m(1, 2) = a.y * a.z * (1 - c) - a.x * s;
    m(2, 0) = a.x * a.z * (1 - c) - a.y * s;
    m(2, 1) = a.y * a.z * (1 - c) + a.x * s;
    m(2, 2) = a.z * a.z + (1 - a.z * a.z) * c;
    return Transform(m);
}

Transform Transform::look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
    const Vec3 dir = normalize(target - eye);
    const Vec3 right = normalize(cross(up, dir));
    const Vec3 new_up = cross(dir, right);
    Mat4 m;
    for (int r = 0; r < 3; ++r) {
        m(r, 0) = right[r];
        m(r, 1) = new_up[r];
        m(r, 2) = dir[r];
        m(r, 3) = eye[r];
    }
    return Transform(m);
}

Vec3 transform_point(const Mat4& m, const Vec3& p) {
    return {m(0, 0) * p.x + m(0, 1) * p.y + m(0, 2) * p.z + m(0, 3),
            m(1, 0) * p.x + m(1, 1) * p.y + m(1, 2) * p.z + m(1, 3),
            m(2, 0) * p.x + m(2, 1) * p.y + m(2, 2) * p.z + m(2, 3)};
}

float mean_scale(const Mat4& m) {
    const float det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
                      m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
                      m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    return std::cbrt(std::fabs(det));
}

Vec3 transform_vector(const Mat4& m, const Vec3& v) {
    return {m(0, 0) * v.x + m(0, 1) * v.y + m(0, 2) * v.z,
            m(1, 0) * v.x + m(1, 1) * v.y + m(1, 2) * v.z,
            m(2, 0) * v.x + m(2, 1) * v.y + m(2, 2) * v.z};
}

Vec3 Transform::point(const Vec3& p) const {
    return transform_point(m_, p);
}

Vec3 Transform::vector(const Vec3& v) const {
    return transform_vector(m_, v);
}

Vec3 Transform::normal(const Vec3& n) const {
    return {inv_(0, 0) * n.x + inv_(1, 0) * n.y + inv_(2, 0) * n.z,
            inv_(0, 1) * n.x + inv_(1, 1) * n.y + inv_(2, 1) * n.z,
            inv_(0, 2) * n.x + inv_(1, 2) * n.y + inv_(2, 2) * n.z};
}

Transform Transform::inverse() const {
    Transform t;
    t.m_ = inv_;
    t.inv_ = m_;
    return t;
}

Transform operator*(const Transform& a, const Transform& b) {
    Transform t;
    t.m_ = a.m_ * b.m_;
    t.inv_ = b.inv_ * a.inv_;
    return t;
}

bool Transform::is_similarity(float* uniform_scale) const {
    const Vec3 c0{m_(0, 0), m_(1, 0), m_(2, 0)}, c1{m_(0, 1), m_(1, 1), m_(2, 1)},
        c2{m_(0, 2), m_(1, 2), m_(2, 2)};
    const float l0 = length(c0), l1 = length(c1), l2 = length(c2);
    const float tol = 1e-4f * std::max(l0, std::max(l1, l2));
    const bool ok = std::fabs(l0 - l1) < tol && std::fabs(l0 - l2) < tol &&
                    std::fabs(dot(c0, c1)) < tol * l0 && std::fabs(dot(c0, c2)) < tol * l0 &&
                    std::fabs(dot(c1, c2)) < tol * l0;
    if (uniform_scale) *uniform_scale = l0;
    return ok;
}

} // namespace umbra
