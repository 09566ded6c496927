#pragma once
// Small value types shared by the whole renderer. Colours are linear Rec.709 RGB triples and use
// the same type as geometric vectors: the renderer is RGB, not spectral.
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace umbra {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 0.31830988618379067154f;
constexpr float kInv4Pi = 0.07957747154594766788f;
constexpr float kInfinity = INFINITY;

struct Vec3 {
    float x = 0, y = 0, z = 0;
    constexpr Vec3() = default;
    constexpr explicit Vec3(float v) : x(v), y(v), z(v) {}
    constexpr Vec3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
    constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr Vec3 operator-() const { return {-x, -y, -z}; }
    Vec3& operator+=(const Vec3& o) {
        x += o.x, y += o.y, z += o.z;
        return *this;
    }
    Vec3& operator-=(const Vec3& o) {
        x -= o.x, y -= o.y, z -= o.z;
        return *this;
    }
    Vec3& operator*=(const Vec3& o) {
        x *= o.x, y *= o.y, z *= o.z;
        return *this;
    }
    Vec3& operator*=(float s) {
        x *= s, y *= s, z *= s;
        return *this;
    }
    Vec3& operator/=(float s) { return *this *= 1.0f / s; }
};
using Rgb = Vec3;

constexpr Vec3 operator+(const Vec3& a, const Vec3& b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
constexpr Vec3 operator-(const Vec3& a, const Vec3& b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
constexpr Vec3 operator*(const Vec3& a, const Vec3& b) {
    return {a.x * b.x, a.y * b.y, a.z * b.z};
}
constexpr Vec3 operator/(const Vec3& a, const Vec3& b) {
    return {a.x / b.x, a.y / b.y, a.z / b.z};
}
constexpr Vec3 operator*(const Vec3& a, float s) {
    return {a.x * s, a.y * s, a.z * s};
}
constexpr Vec3 operator*(float s, const Vec3& a) {
    return {a.x * s, a.y * s, a.z * s};
}
constexpr Vec3 operator/(const Vec3& a, float s) {
    return a * (1.0f / s);
}

constexpr float dot(const Vec3& a, const Vec3& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(const Vec3& a) {
    return std::sqrt(dot(a, a));
}
inline Vec3 normalize(const Vec3& a) {
    return a / length(a);
}
inline Vec3 min(const Vec3& a, const Vec3& b) {
    return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
inline Vec3 max(const Vec3& a, const Vec3& b) {
    return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
inline float max_component(const Vec3& a) {
    return std::max(a.x, std::max(a.y, a.z));
}
inline float min_component(const Vec3& a) {
    return std::min(a.x, std::min(a.y, a.z));
}
inline bool is_black(const Vec3& a) {
    return a.x == 0 && a.y == 0 && a.z == 0;
}
inline bool is_finite(const Vec3& a) {
    return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}
inline float mean(const Vec3& a) {
    return (a.x + a.y + a.z) * (1.0f / 3);
}
inline float luminance(const Rgb& c) {
    return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}
inline Vec3 exp(const Vec3& a) {
    return {std::exp(a.x), std::exp(a.y), std::exp(a.z)};
}

struct Vec2 {
    float x = 0, y = 0;
};

struct Ray {
    Vec3 o, d; // d is unit length everywhere in the renderer
    // Shutter position in [0, 1] (core/math/motion.h): every ray of a path carries its camera
    // sample's time, so moving objects are where they were at that instant.
    float time = 0;
    Vec3 at(float t) const { return o + d * t; }
};

// Orthonormal basis around a unit vector (Duff et al. 2017 construction, branch-free).
struct Frame {
    Vec3 s, t, n;
    explicit Frame(const Vec3& n_) : n(n_) {
        const float sign = std::copysign(1.0f, n.z);
        const float a = -1.0f / (sign + n.z);
        const float b = n.x * n.y * a;
        s = {1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x};
        t = {b, sign + n.y * n.y * a, -n.y};
    }
    Vec3 to_local(const Vec3& v) const { return {dot(v, s), dot(v, t), dot(v, n)}; }
    Vec3 to_world(const Vec3& v) const { return s * v.x + t * v.y + n * v.z; }
};

struct Bounds3 {
    Vec3 lo{kInfinity}, hi{-kInfinity};
    void extend(const Vec3& p) { lo = min(lo, p), hi = max(hi, p); }
    bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    // Slab test; returns the parametric overlap of the ray with the box within [t0, t1].
    bool intersect(const Ray& r, float& t0, float& t1) const {
        for (int a = 0; a < 3; ++a) {
            const float inv = 1.0f / r.d[a];
            float tn = (lo[a] - r.o[a]) * inv, tf = (hi[a] - r.o[a]) * inv;
            if (tn > tf) std::swap(tn, tf);
            t0 = tn > t0 ? tn : t0;
            t1 = tf < t1 ? tf : t1;
            if (t0 > t1) return false;
        }
        return true;
    }
};

} // namespace umbra
