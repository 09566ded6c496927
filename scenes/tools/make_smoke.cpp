// make_smoke: writes a procedural smoke density grid (OpenVDB FloatGrid "density") for test
// scenes, so the repository does not have to ship large .vdb assets. Kind `fire` instead writes
// the grid set of a Blender 3.4 mantaflow smoke+fire cache frame (density, flame, temperature,
// velocity, color, phi) so the renderer can be tested on a Blender-like bake.
//
// World space is the unit cube [0,1]^3 with Y up; voxel (i,j,k) for i,j,k in [0,res) is sampled
// at ((i+0.5)/res, (j+0.5)/res, (k+0.5)/res).

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>

#include "vdb_output.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

namespace {

using Vec3 = openvdb::Vec3f;

constexpr int kExitBadArgs = 2;
constexpr int kExitFailure = 1;

// Gradient noise and its fBm stay within about +-1.01 (measured); the margin keeps the culling
// bounds below conservative.
constexpr float kNoiseBound = 1.1f;
// Rounded up for the same reason.
constexpr float kSqrt2 = 1.4143f;

float clamp01(float x) {
    return std::clamp(x, 0.0f, 1.0f);
}

float smoothstep(float edge0, float edge1, float x) {
    const float t = clamp01((x - edge0) / (edge1 - edge0));
    return t * t * (3.0f - 2.0f * t);
}

float lerp(float a, float b, float t) {
    return a + t * (b - a);
}

// splitmix64 rather than std:: distributions, whose output is implementation-defined, so the
// same seed gives the same smoke with any standard library.
uint64_t splitmix64(uint64_t& state) {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

float random01(uint64_t& state) {
    return static_cast<float>(splitmix64(state) >> 40) / static_cast<float>(1ull << 24);
}

// Improved-Perlin-style gradient noise over a seeded permutation table.
class GradientNoise {
public:
    explicit GradientNoise(uint64_t seed) {
        std::iota(perm_.begin(), perm_.begin() + 256, 0);
        uint64_t state = seed;
        for (int i = 255; i > 0; --i) {
            const auto j = static_cast<int>(splitmix64(state) % static_cast<uint64_t>(i + 1));
            std::swap(perm_[i], perm_[j]);
        }
        std::copy(perm_.begin(), perm_.begin() + 256, perm_.begin() + 256);
    }

    float operator()(const Vec3& p) const {
        const float fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
        const int X = static_cast<int>(fx) & 255;
        const int Y = static_cast<int>(fy) & 255;
        const int Z = static_cast<int>(fz) & 255;
        const float x = p.x() - fx, y = p.y() - fy, z = p.z() - fz;
        const float u = fade(x), v = fade(y), w = fade(z);

        const int A = perm_[X] + Y, AA = perm_[A] + Z, AB = perm_[A + 1] + Z;
        const int B = perm_[X + 1] + Y, BA = perm_[B] + Z, BB = perm_[B + 1] + Z;

        const float x00 = lerp(grad(perm_[AA], x, y, z), grad(perm_[BA], x - 1, y, z), u);
        const float x10 = lerp(grad(perm_[AB], x, y - 1, z), grad(perm_[BB], x - 1, y - 1, z), u);
        const float x01 =
            lerp(grad(perm_[AA + 1], x, y, z - 1), grad(perm_[BA + 1], x - 1, y, z - 1), u);
        const float x11 =
            lerp(grad(perm_[AB + 1], x, y - 1, z - 1), grad(perm_[BB + 1], x - 1, y - 1, z - 1), u);
        return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
    }

    // Normalised by the amplitude sum so the result stays within the single-octave range.
    float fbm(Vec3 p, int octaves) const {
        float sum = 0.0f, amp = 1.0f, norm = 0.0f;
        for (int o = 0; o < octaves; ++o) {
            sum += amp * (*this)(p);
            norm += amp;
            amp *= 0.5f;
            // Non-integer lacunarity and a shift per octave keep the octaves' lattices from
            // lining up, which would otherwise show as axis-aligned streaks.
            p = p * 2.03f + Vec3(17.31f, 5.17f, 11.73f);
        }
        return sum / norm;
    }

    // |noise| folded to [-1, 1.2]: rounded, cauliflower-like billows suit a bursting puff.
    float billow(Vec3 p, int octaves) const {
        float sum = 0.0f, amp = 1.0f, norm = 0.0f;
        for (int o = 0; o < octaves; ++o) {
            sum += amp * (2.0f * std::abs((*this)(p)) - 1.0f);
            norm += amp;
            amp *= 0.5f;
            p = p * 2.03f + Vec3(17.31f, 5.17f, 11.73f);
        }
        return sum / norm;
    }

    Vec3 fbm3(const Vec3& p, int octaves) const {
        // Distant offsets decorrelate the three components while sharing one table.
        return Vec3(fbm(p, octaves), fbm(p + Vec3(31.7f, 12.3f, 47.1f), octaves),
                    fbm(p + Vec3(-23.9f, 41.3f, -7.7f), octaves));
    }

private:
    static float fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }

    static float grad(int hash, float x, float y, float z) {
        const int h = hash & 15;
        const float u = h < 8 ? x : y;
        const float v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
        return ((h & 1) ? -u : u) + ((h & 2) ? -v : v);
    }

    std::array<int, 512> perm_{};
};

// Fades to exactly zero in the outermost voxel layer so the active region never touches the
// cube's faces; `floor` false leaves the bottom face open for smoke that sits on the ground.
class EdgeWindow {
public:
    EdgeWindow(int res, bool floor) : voxel_(1.0f / static_cast<float>(res)), floor_(floor) {}

    float operator()(const Vec3& p) const {
        float w = ramp(p.x()) * ramp(1.0f - p.x()) * ramp(p.z()) * ramp(1.0f - p.z()) *
                  ramp(1.0f - p.y());
        if (floor_) w *= ramp(p.y());
        return w;
    }

private:
    float ramp(float dist) const { return smoothstep(voxel_, voxel_ + 0.03f, dist); }

    float voxel_;
    bool floor_;
};

// A rising plume: a thin jet at the source that widens, leans, curls and breaks up into wisps
// as turbulence grows with height.
class PlumeField {
public:
    PlumeField(uint64_t seed, int frame, int res) : noise_(seed), window_(res, true) {
        uint64_t state = seed ^ 0x5EEDC0FFEEull;
        const float angle = 6.2831853f * random01(state);
        leanX_ = std::cos(angle);
        leanZ_ = std::sin(angle);
        curlPhaseA_ = 6.2831853f * random01(state);
        curlPhaseB_ = 6.2831853f * random01(state);
        // Moving the noise domain down makes the turbulence rise with the frame number.
        rise_ = Vec3(0.0f, 0.012f * static_cast<float>(frame), 0.0f);
    }

    float density(const Vec3& p) const {
        const float t0 = heightParam(p.y());
        // Two warp scales: a slow one bends the whole column, a fast one tears at its edges.
        const Vec3 sway = noise_.fbm3((p - rise_ * 0.5f) * 1.3f + Vec3(9.1f, 2.3f, 4.7f), 2);
        const Vec3 tear = noise_.fbm3((p - rise_) * 3.0f, 3);
        const Vec3 pw = p + sway * swayAmp(t0) + tear * warpAmp(t0);

        const float t = heightParam(pw.y());
        float cx, cz;
        centre(t, cx, cz);
        const float dx = pw.x() - cx, dz = pw.z() - cz;
        const float below = std::max(0.0f, kSourceY - pw.y());
        const float d = std::sqrt(dx * dx + dz * dz + below * below) / radius(t);

        const float n = noise_.fbm((pw - rise_) * 9.0f + Vec3(3.1f, 7.7f, 1.9f), 5);
        const float shape = 1.0f - d + turbulence(t) * n;
        if (shape <= 0.0f) return 0.0f;

        float dens = smoothstep(0.0f, 0.6f, shape);
        // Ridges of |noise| are thin sheets; carving the column with them gives the wisps and
        // folds that make it read as smoke instead of a solid cone.
        const float m = noise_.fbm((pw - rise_) * 13.0f + Vec3(8.3f, 1.1f, 6.2f), 4);
        const float wisps = smoothstep(0.1f, 1.0f, 1.0f - 2.2f * std::abs(m));
        dens *= lerp(1.0f, wisps, 0.3f + 0.6f * t);
        dens *= 1.0f - 0.55f * t;                 // dilutes as it spreads
        dens *= 1.0f - smoothstep(0.7f, 1.0f, t); // dissipates before the top
        return dens * window_(p);
    }

    // Conservative bound on the horizontal distance from the cube's vertical axis of any voxel
    // in the row at height y that can have density; negative when the whole row is empty.
    float rowRadius(float y) const {
        const float t = heightParam(y);
        const float warp = kNoiseBound * (warpAmp(t) + swayAmp(t));
        if (y - warp > kTop) return -1.0f;
        const float th = heightParam(y + warp);
        const float maxCentreOffset = kLean + kCurl * kSqrt2;
        return maxCentreOffset + radius(th) * (1.0f + kNoiseBound * turbulence(th)) + warp * kSqrt2;
    }

private:
    static constexpr float kSourceY = 0.05f;
    static constexpr float kTop = 0.93f;
    static constexpr float kLean = 0.12f;
    static constexpr float kCurl = 0.03f;

    static float heightParam(float y) { return clamp01((y - kSourceY) / (kTop - kSourceY)); }
    static float radius(float t) { return 0.025f + 0.16f * std::pow(t, 0.75f); }
    static float turbulence(float t) { return 0.3f + 1.1f * t; }
    static float warpAmp(float t) { return 0.008f + 0.07f * t; }
    static float swayAmp(float t) { return 0.1f * t * std::sqrt(t); }

    void centre(float t, float& cx, float& cz) const {
        const float lean = kLean * t * t;
        cx = 0.5f + lean * leanX_ + kCurl * t * std::sin(7.0f * t + curlPhaseA_);
        cz = 0.5f + lean * leanZ_ + kCurl * t * std::cos(5.5f * t + curlPhaseB_);
    }

    GradientNoise noise_;
    EdgeWindow window_;
    float leanX_ = 1.0f, leanZ_ = 0.0f;
    float curlPhaseA_ = 0.0f, curlPhaseB_ = 0.0f;
    Vec3 rise_;
};

// Smoke bursting out of a manhole: a low, wide, billowing puff over the hole whose size grows
// with frame / frames, fed by a narrow column above the hole.
class ManholeField {
public:
    ManholeField(uint64_t seed, int frame, int frames, int res)
        : noise_(seed), window_(res, false) {
        const float f = static_cast<float>(frame);
        progress_ = f / static_cast<float>(frames);
        const float growth = std::pow(progress_, 0.6f);
        radius_ = 0.06f + 0.3f * growth;
        height_ = 0.04f + 0.26f * std::pow(progress_, 0.7f);
        // Shrinking the noise frequency as the puff grows makes its billows expand with it
        // instead of the puff sliding over a fixed noise pattern.
        noiseScale_ = 6.0f / (0.45f + 0.55f * growth);
        drift_ = kDrift * f;
        warpAmp_ = 0.01f + 0.18f * radius_;
        // Growth rates per frame, by central differences of the curves above.
        const auto radius_at = [&](float g) {
            return 0.06f + 0.3f * std::pow(std::max(g, 0.0f) / float(frames), 0.6f);
        };
        const auto height_at = [&](float g) {
            return 0.04f + 0.26f * std::pow(std::max(g, 0.0f) / float(frames), 0.7f);
        };
        radiusRate_ = radius_at(f + 0.5f) - radius_at(f - 0.5f);
        heightRate_ = height_at(f + 0.5f) - height_at(f - 0.5f);
    }

    float density(const Vec3& p) const {
        const Vec3 q = (p - kSource) * noiseScale_ + drift_;
        const Vec3 pw = p + noise_.fbm3(q, 3) * warpAmp_;
        const Vec3 rel = pw - kSource;

        const float horiz2 = rel.x() * rel.x() + rel.z() * rel.z();
        const float d =
            std::sqrt(horiz2 / (radius_ * radius_) + rel.y() * rel.y() / (height_ * height_));
        const float n = noise_.billow(q * 1.7f + Vec3(5.3f, 2.9f, 8.1f), 5);
        const float puff = 1.0f - d + kTurbulence * n;

        // The column ends smoothly a little above the puff's nominal height.
        const float columnUp = rel.y() / (kColumnTop * height_);
        const float column =
            std::min(1.0f - std::sqrt(horiz2) / kHoleRadius, 1.0f - columnUp) + kColumnNoise * n;

        const float shape = std::max(puff, column);
        if (shape <= 0.0f) return 0.0f;

        float dens = smoothstep(0.0f, 0.35f, shape);
        // Milder sheet carving than the plume's: enough to break up the puff's interior.
        const float m = noise_.fbm(q * 2.6f + Vec3(8.3f, 1.1f, 6.2f), 4);
        dens *= lerp(1.0f, smoothstep(0.1f, 1.0f, 1.0f - 2.2f * std::abs(m)), 0.45f);
        // Denser low down where the hole feeds it; thinner overall as the same smoke spreads.
        dens *= 1.0f - 0.4f * clamp01(rel.y() / height_);
        dens *= 1.0f - 0.3f * progress_;
        return dens * window_(p);
    }

    // How the smoke moves, in grid units per frame: the puff's growth (its shape scales about
    // the hole with its radius and height) and the drift of its noise pattern. This is the
    // motion that carries one frame's smoke into the next, so velocity blur smears each frame
    // along the way the sequence goes.
    Vec3 velocity(const Vec3& p) const {
        const Vec3 rel = p - kSource;
        return Vec3(rel.x() * radiusRate_ / radius_, rel.y() * heightRate_ / height_,
                    rel.z() * radiusRate_ / radius_) -
               kDrift / noiseScale_;
    }

    float rowRadius(float y) const {
        const float warp = kNoiseBound * warpAmp_;
        const float puffReach = 1.0f + kTurbulence * kBillowBound;
        const float columnReach = 1.0f + kColumnNoise * kBillowBound;
        const float maxHeight = std::max(height_ * puffReach, kColumnTop * height_ * columnReach);
        if (y - warp > maxHeight) return -1.0f;
        return std::max(radius_ * puffReach, kHoleRadius * columnReach) + warp * kSqrt2;
    }

private:
    static constexpr float kHoleRadius = 0.05f;
    static constexpr float kTurbulence = 0.45f;
    static constexpr float kColumnTop = 0.85f;
    static constexpr float kColumnNoise = 0.2f;
    static constexpr float kBillowBound = 2.0f * kNoiseBound - 1.0f;
    inline static const Vec3 kSource{0.5f, 0.0f, 0.5f};
    inline static const Vec3 kDrift{0.02f, -0.05f, 0.012f}; // noise space, per frame

    GradientNoise noise_;
    EdgeWindow window_;
    float progress_ = 1.0f;
    float radius_ = 0.0f, height_ = 0.0f;
    float radiusRate_ = 0.0f, heightRate_ = 0.0f;
    float noiseScale_ = 1.0f;
    float warpAmp_ = 0.0f;
    Vec3 drift_;
};

// One voxel's scalar values for kind `fire`; velocity and colour are derived from them.
struct FireSample {
    float density = 0.0f;
    float flame = 0.0f;
    float temperature = 0.0f;
};

// A fire on the ground: a flickering tongue of flame over a round burner in the lower ~40% of
// the cube, hot air above it, and smoke rising from the flame's tips that widens and thins with
// height. Scalars follow mantaflow's conventions: flame and temperature are normalised to [0,1]
// (temperature 0 is ambient), colour is stored premultiplied by density.
class FireField {
public:
    FireField(uint64_t seed, int frame, int frames, int res) : noise_(seed), window_(res, true) {
        uint64_t state = seed ^ 0xF1AEC0FFEEull;
        const float flickerA = 6.2831853f * random01(state);
        const float flickerB = 6.2831853f * random01(state);
        curlPhaseA_ = 6.2831853f * random01(state);
        curlPhaseB_ = 6.2831853f * random01(state);
        // Integer multiples of one phase that runs once over the sequence: consecutive frames
        // change smoothly and frame `frames` flickers like frame 0, so the sequence loops.
        const float phase = 6.2831853f * static_cast<float>(frame) / static_cast<float>(frames);
        const float flicker =
            0.6f * std::sin(3.0f * phase + flickerA) + 0.4f * std::sin(5.0f * phase + flickerB);
        tipY_ = kSourceY + (kFlameTop - kSourceY) * (0.85f + 0.15f * flicker);
        // Scrolling the flame's noise upwards makes its tongues lick up and break off; the slow
        // circular drift keeps the scroll from being a pure translation that would look looped.
        flameScroll_ = Vec3(0.15f * std::cos(phase), 1.6f * phase, 0.15f * std::sin(phase));
        smokeRise_ = Vec3(0.0f, 0.015f * static_cast<float>(frame), 0.0f);
    }

    FireSample sample(const Vec3& p) const {
        FireSample s;
        const float w = window_(p);
        if (w <= 0.0f) return s;

        // Flame.
        float flameShape = -1.0f, flameH = 0.0f;
        if (p.y() < flameReachTop()) {
            const float h0 = flameHeight(p.y());
            const Vec3 sway =
                noise_.fbm3(p * 4.0f - flameScroll_ * 0.5f + Vec3(2.7f, 0.0f, 6.1f), 2);
            const Vec3 pw = p + sway * flameWarpAmp(h0);
            flameH = flameHeight(pw.y());
            const float hc = std::clamp(flameH, 0.0f, 0.999f);
            // Wide over the burner, narrowing to a point at the tip.
            const float width = kBurnerRadius * std::pow(1.0f - hc, 0.55f) + 1e-3f;
            const float dx = pw.x() - 0.5f, dz = pw.z() - 0.5f;
            const float below = std::max(0.0f, kSourceY - pw.y()) / (0.5f * kBurnerRadius);
            float d = std::sqrt((dx * dx + dz * dz) / (width * width) + below * below);
            // Past the nominal tip only noise tongues survive, and not for long.
            d += kTipFalloff * std::max(0.0f, flameH - 1.0f);
            const float n = noise_.fbm(pw * 7.0f - flameScroll_ + Vec3(4.3f, 0.0f, 9.7f), 4);
            flameShape = 1.0f - d + flameTurbulence(flameH) * n;
            // Saturating well inside the shape gives the bright core; dimmer towards the tip.
            s.flame = smoothstep(0.0f, 0.45f, flameShape) *
                      lerp(1.0f, 0.35f, smoothstep(0.3f, 1.2f, flameH)) * w;
        }

        // Smoke: a plume-like column starting in the flame's upper part.
        const float t0 = smokeParam(p.y());
        const Vec3 sway = noise_.fbm3((p - smokeRise_ * 0.5f) * 1.3f + Vec3(9.1f, 2.3f, 4.7f), 2);
        const Vec3 tear = noise_.fbm3((p - smokeRise_) * 3.0f, 3);
        const Vec3 pw = p + sway * smokeSwayAmp(t0) + tear * smokeWarpAmp(t0);
        const float t = smokeParam(pw.y());
        float cx, cz;
        smokeCentre(t, cx, cz);
        const float dx = pw.x() - cx, dz = pw.z() - cz;
        const float below = std::max(0.0f, kSmokeBase - pw.y());
        const float d = std::sqrt(dx * dx + dz * dz + below * below) / smokeRadius(t);
        const float n = noise_.fbm((pw - smokeRise_) * 9.0f + Vec3(3.1f, 7.7f, 1.9f), 5);
        const float shape = 1.0f - d + smokeTurbulence(t) * n;
        if (shape > 0.0f) {
            float dens = smoothstep(0.0f, 0.5f, shape);
            const float m = noise_.fbm((pw - smokeRise_) * 13.0f + Vec3(8.3f, 1.1f, 6.2f), 4);
            const float wisps = smoothstep(0.1f, 1.0f, 1.0f - 2.2f * std::abs(m));
            dens *= lerp(1.0f, wisps, 0.25f + 0.6f * t);
            dens *= 1.0f - 0.55f * t;                  // dilutes as it widens
            dens *= 1.0f - smoothstep(0.75f, 1.0f, t); // dissipates before the top
            // Smoke forms at the flame's tips: thick smoke lower down would hide the flame.
            dens *= smoothstep(tipY_ - 0.1f, tipY_ + 0.03f, pw.y());
            s.density = dens * w;
        }

        // Temperature: hot in and just around the flame, then a column of hot air that follows
        // the smoke (unwarped by the fine noise, as heat diffuses faster) and cools with height.
        const float halo = 0.9f * smoothstep(-0.3f, 0.45f, flameShape) *
                           (1.0f - 0.3f * smoothstep(0.5f, 1.3f, flameH));
        const float cooling = std::exp(-std::max(0.0f, p.y() - tipY_) / kHeatFalloff);
        const float column = 0.85f * smoothstep(0.0f, 0.8f, 1.0f - d) * cooling;
        s.temperature = clamp01(std::max({s.flame, halo, column})) * w;
        return s;
    }

    // Hot air rises faster; the swirl about the axis and the noise are there so the grid is not
    // trivially uniform.
    Vec3 velocity(const Vec3& p, float temperature) const {
        const float dx = p.x() - 0.5f, dz = p.z() - 0.5f;
        const float t = smokeParam(p.y());
        const Vec3 turb = noise_.fbm3((p - smokeRise_) * 5.0f + Vec3(1.3f, 8.9f, 3.3f), 2);
        return Vec3(-kSwirl * dz + 0.3f * t * dx, 0.3f + 1.2f * temperature,
                    kSwirl * dx + 0.3f * t * dz) +
               turb * 0.15f;
    }

    // Mantaflow's smoke colour: darker near the flame, a warm grey higher up.
    Vec3 colour(float y) const {
        const float s = smoothstep(tipY_ - 0.05f, 0.85f, y);
        return Vec3(0.2f, 0.2f, 0.2f) + (Vec3(0.5f, 0.45f, 0.4f) - Vec3(0.2f, 0.2f, 0.2f)) * s;
    }

    // Conservative bound on the horizontal distance from the cube's vertical axis of any voxel
    // in the row at height y that can have any non-zero value; negative when the row is empty.
    float rowRadius(float y) const {
        float r = -1.0f;
        const float flameWarp = kNoiseBound * flameWarpAmp(flameHeight(y));
        if (y - flameWarp < flameReachTop()) {
            // The halo reaches d < 1.3 + turbulence * noise; the width never exceeds the burner.
            r = kBurnerRadius * (1.3f + kNoiseBound * flameTurbulence(1.0f)) + flameWarp * kSqrt2;
        }
        const float t = smokeParam(y);
        const float warp = kNoiseBound * (smokeWarpAmp(t) + smokeSwayAmp(t));
        if (y - warp <= kTop) {
            const float th = smokeParam(y + warp);
            r = std::max(r, kCurl * kSqrt2 +
                                smokeRadius(th) * (1.0f + kNoiseBound * smokeTurbulence(th)) +
                                warp * kSqrt2);
        }
        return r;
    }

private:
    static constexpr float kSourceY = 0.04f;
    static constexpr float kBurnerRadius = 0.11f;
    static constexpr float kFlameTop = 0.36f; // nominal tip at full flicker; tongues lick higher
    static constexpr float kTipFalloff = 4.0f;
    static constexpr float kSmokeBase = 0.24f;
    static constexpr float kTop = 0.93f;
    static constexpr float kCurl = 0.03f;
    static constexpr float kHeatFalloff = 0.12f;
    static constexpr float kSwirl = 2.0f;

    float flameHeight(float y) const { return (y - kSourceY) / (tipY_ - kSourceY); }
    // Above this height the flame's shape stays below the halo's -0.3 for any noise value:
    // kTipFalloff * (h - 1) > 1.3 + kNoiseBound * flameTurbulence(1) (turbulence is capped).
    float flameReachTop() const {
        const float hMax = 1.0f + (1.3f + kNoiseBound * flameTurbulence(1.0f)) / kTipFalloff;
        return kSourceY + hMax * (tipY_ - kSourceY) + kNoiseBound * flameWarpAmp(hMax);
    }
    static float flameTurbulence(float h) { return 0.25f + 0.5f * clamp01(h); }
    static float flameWarpAmp(float h) { return 0.01f + 0.04f * clamp01(h); }

    static float smokeParam(float y) { return clamp01((y - kSmokeBase) / (kTop - kSmokeBase)); }
    static float smokeRadius(float t) { return 0.06f + 0.22f * std::pow(t, 0.8f); }
    static float smokeTurbulence(float t) { return 0.35f + 0.9f * t; }
    static float smokeWarpAmp(float t) { return 0.008f + 0.06f * t; }
    static float smokeSwayAmp(float t) { return 0.08f * t * std::sqrt(t); }

    void smokeCentre(float t, float& cx, float& cz) const {
        cx = 0.5f + kCurl * t * std::sin(6.0f * t + curlPhaseA_);
        cz = 0.5f + kCurl * t * std::cos(4.5f * t + curlPhaseB_);
    }

    GradientNoise noise_;
    EdgeWindow window_;
    float tipY_ = kFlameTop;
    float curlPhaseA_ = 0.0f, curlPhaseB_ = 0.0f;
    Vec3 flameScroll_;
    Vec3 smokeRise_;
};

struct Options {
    std::string out;
    std::string kind = "plume";
    int res = 64;
    int frame = 1;
    int frames = 24;
    uint64_t seed = 7;
    float fps = 24; // the manhole's velocity grid is per second at this frame rate
};

void printUsage(std::FILE* to) {
    std::fprintf(to, "usage: make_smoke --out FILE [--kind plume|manhole|fire]\n"
                     "                  [--res N (default 64)] [--frame F (default 1)]\n"
                     "                  [--frames T (default 24)] [--seed S (default 7)]\n");
}

template <typename T> bool parseNumber(std::string_view text, T& value) {
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value);
    return ec == std::errc() && ptr == end && !text.empty();
}

// Returns the exit code to stop with, or nothing to carry on.
std::optional<int> parseArgs(int argc, char** argv, Options& opts) {
    auto fail = [](const std::string& msg) {
        std::fprintf(stderr, "make_smoke: %s\n", msg.c_str());
        printUsage(stderr);
        return std::optional<int>(kExitBadArgs);
    };
    for (int i = 1; i < argc; ++i) {
        const std::string_view arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            printUsage(stdout);
            return 0;
        }
        if (arg != "--out" && arg != "--kind" && arg != "--res" && arg != "--frame" &&
            arg != "--frames" && arg != "--seed")
            return fail("unknown argument '" + std::string(arg) + "'");
        // A value that looks like an option means the real value was left out.
        if (i + 1 >= argc || std::string_view(argv[i + 1]).starts_with("--"))
            return fail(std::string(arg) + " needs a value");
        const std::string_view value = argv[++i];
        const std::string shown = "'" + std::string(value) + "'";

        if (arg == "--out") {
            if (value.empty()) return fail("--out needs a non-empty file name");
            opts.out = value;
        } else if (arg == "--kind") {
            if (value != "plume" && value != "manhole" && value != "fire")
                return fail("--kind must be plume, manhole or fire, got " + shown);
            opts.kind = value;
        } else if (arg == "--res") {
            if (!parseNumber(value, opts.res) || opts.res < 8 || opts.res > 1024)
                return fail("--res must be an integer in [8, 1024], got " + shown);
        } else if (arg == "--frame") {
            if (!parseNumber(value, opts.frame) || opts.frame < 1)
                return fail("--frame must be an integer >= 1, got " + shown);
        } else if (arg == "--frames") {
            if (!parseNumber(value, opts.frames) || opts.frames < 1)
                return fail("--frames must be an integer >= 1, got " + shown);
        } else {
            if (!parseNumber(value, opts.seed))
                return fail("--seed must be a non-negative integer, got " + shown);
        }
    }
    if (opts.out.empty()) return fail("--out is required");
    if (opts.frame > opts.frames)
        return fail("--frame " + std::to_string(opts.frame) + " is past --frames " +
                    std::to_string(opts.frames));
    return std::nullopt;
}

template <typename Field>
void fillGrid(const Field& field, int res, openvdb::FloatGrid& grid, float& maxDensity) {
    auto acc = grid.getAccessor();
    const float inv = 1.0f / static_cast<float>(res);
    for (int j = 0; j < res; ++j) {
        const float y = (static_cast<float>(j) + 0.5f) * inv;
        const float r = field.rowRadius(y);
        if (r < 0.0f) continue;
        const float r2 = r * r;
        for (int k = 0; k < res; ++k) {
            const float z = (static_cast<float>(k) + 0.5f) * inv;
            const float dz = z - 0.5f;
            if (dz * dz > r2) continue;
            for (int i = 0; i < res; ++i) {
                const float x = (static_cast<float>(i) + 0.5f) * inv;
                const float dx = x - 0.5f;
                if (dx * dx + dz * dz > r2) continue;
                const float v = field.density(Vec3(x, y, z));
                // Only meaningful density is stored, so the tree stays sparse.
                if (v > 1e-4f) {
                    acc.setValue(openvdb::Coord(i, j, k), v);
                    maxDensity = std::max(maxDensity, v);
                }
            }
        }
    }
}

// Active-voxel count and value range of one grid, for the summary line.
struct GridStats {
    uint64_t voxels = 0;
    float min = 0.0f, max = 0.0f;

    void add(float v) {
        min = voxels == 0 ? v : std::min(min, v);
        max = voxels == 0 ? v : std::max(max, v);
        ++voxels;
    }
};

struct FireGrids {
    openvdb::FloatGrid::Ptr density, flame, temperature, phi;
    openvdb::Vec3SGrid::Ptr velocity, color;
};

struct FireStats {
    GridStats density, flame, temperature, velocity, color;
};

// Below these a value is noise-level, and storing it would only make the trees less sparse.
constexpr float kMinDensity = 1e-4f;
constexpr float kMinFlame = 1e-4f;
// Mantaflow's normalised temperature: about 0.01 is where a bake stops being warmer than ambient.
constexpr float kMinTemperature = 0.01f;

void fillFireGrids(const FireField& field, int res, FireGrids& grids, FireStats& stats) {
    auto density = grids.density->getAccessor();
    auto flame = grids.flame->getAccessor();
    auto temperature = grids.temperature->getAccessor();
    auto velocity = grids.velocity->getAccessor();
    auto color = grids.color->getAccessor();
    const float inv = 1.0f / static_cast<float>(res);
    for (int j = 0; j < res; ++j) {
        const float y = (static_cast<float>(j) + 0.5f) * inv;
        const float r = field.rowRadius(y);
        if (r < 0.0f) continue;
        const float r2 = r * r;
        const Vec3 colour = field.colour(y);
        for (int k = 0; k < res; ++k) {
            const float z = (static_cast<float>(k) + 0.5f) * inv;
            const float dz = z - 0.5f;
            if (dz * dz > r2) continue;
            for (int i = 0; i < res; ++i) {
                const float x = (static_cast<float>(i) + 0.5f) * inv;
                const float dx = x - 0.5f;
                if (dx * dx + dz * dz > r2) continue;
                const Vec3 p(x, y, z);
                const FireSample s = field.sample(p);
                const openvdb::Coord ijk(i, j, k);
                const bool hasDensity = s.density > kMinDensity;
                const bool hasFlame = s.flame > kMinFlame;
                const bool hasTemperature = s.temperature > kMinTemperature;
                if (hasDensity) {
                    density.setValue(ijk, s.density);
                    stats.density.add(s.density);
                    const Vec3 c = colour * s.density;
                    color.setValue(ijk, c);
                    stats.color.add(c.length());
                }
                if (hasFlame) {
                    flame.setValue(ijk, s.flame);
                    stats.flame.add(s.flame);
                }
                if (hasTemperature) {
                    temperature.setValue(ijk, s.temperature);
                    stats.temperature.add(s.temperature);
                }
                // Velocity only where something moves, as in a sparse mantaflow cache.
                if (hasDensity || hasFlame || hasTemperature) {
                    const Vec3 v = field.velocity(p, s.temperature);
                    velocity.setValue(ijk, v);
                    stats.velocity.add(v.length());
                }
            }
        }
    }
}

// Mantaflow writes some grids that are -1 everywhere (e.g. "phi" outside any obstacle or
// liquid). A background of -1 alone would make the grid empty, which readers may skip, so a
// small corner block is stored as active voxels (per voxel, so it lands in a leaf, not a tile).
void fillConstantBlock(openvdb::FloatGrid& grid, int res, float value) {
    auto acc = grid.getAccessor();
    const int n = std::min(res, 8);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) acc.setValueOn(openvdb::Coord(i, j, k), value);
}

template <typename GridT>
typename GridT::Ptr makeGrid(const std::string& name, typename GridT::ValueType background,
                             const Options& opts) {
    auto grid = GridT::create(background);
    grid->setName(name);
    // OpenVDB places voxel (i,j,k)'s value at index point (i,j,k); shifting by half a voxel puts
    // it at (i+0.5)/res, where it was sampled, so the voxels tile [0,1]^3 exactly.
    auto transform = openvdb::math::Transform::createLinearTransform(1.0 / opts.res);
    transform->postTranslate(openvdb::Vec3d(0.5 / opts.res));
    grid->setTransform(transform);
    grid->insertMeta("umbra_kind", openvdb::StringMetadata(opts.kind));
    grid->insertMeta("umbra_frame", openvdb::Int32Metadata(opts.frame));
    grid->insertMeta("umbra_frames", openvdb::Int32Metadata(opts.frames));
    grid->insertMeta("umbra_seed", openvdb::Int64Metadata(static_cast<int64_t>(opts.seed)));
    return grid;
}

bool writeGrids(const openvdb::GridCPtrVec& grids, const std::string& out) {
    return umbra_tools::writeGridsAtomically(grids, out, "make_smoke");
}

using umbra_tools::secondsSince;

int runFire(const Options& opts, std::chrono::steady_clock::time_point start) {
    FireGrids grids;
    grids.density = makeGrid<openvdb::FloatGrid>("density", 0.0f, opts);
    grids.flame = makeGrid<openvdb::FloatGrid>("flame", 0.0f, opts);
    grids.temperature = makeGrid<openvdb::FloatGrid>("temperature", 0.0f, opts);
    grids.phi = makeGrid<openvdb::FloatGrid>("phi", -1.0f, opts);
    grids.velocity = makeGrid<openvdb::Vec3SGrid>("velocity", Vec3(0.0f), opts);
    grids.color = makeGrid<openvdb::Vec3SGrid>("color", Vec3(0.0f), opts);
    for (const auto& g : {grids.density, grids.flame, grids.temperature, grids.phi})
        g->setGridClass(openvdb::GRID_FOG_VOLUME);
    // Blender's cache stores these two as half floats by default; temperature stays full
    // precision so a reader meets both encodings in one file.
    grids.density->setSaveFloatAsHalf(true);
    grids.flame->setSaveFloatAsHalf(true);

    FireStats stats;
    fillFireGrids(FireField(opts.seed, opts.frame, opts.frames, opts.res), opts.res, grids, stats);
    fillConstantBlock(*grids.phi, opts.res, -1.0f);

    if (!writeGrids(
            {grids.density, grids.flame, grids.temperature, grids.velocity, grids.color, grids.phi},
            opts.out))
        return kExitFailure;

    const double seconds = secondsSince(start);
    auto show = [](const char* name, const GridStats& g, const char* what) {
        std::printf("  %-11s %8llu voxels, %s %.4f .. %.4f\n", name,
                    static_cast<unsigned long long>(g.voxels), what, g.min, g.max);
    };
    std::printf("make_smoke: wrote fire grids to %s (res %d, frame %d/%d, seed %llu), %.2f s:\n",
                opts.out.c_str(), opts.res, opts.frame, opts.frames,
                static_cast<unsigned long long>(opts.seed), seconds);
    show("density", stats.density, "value");
    show("flame", stats.flame, "value");
    show("temperature", stats.temperature, "value");
    show("velocity", stats.velocity, "|v|");
    show("color", stats.color, "|c|");
    std::printf("  %-11s %8llu voxels, constant -1\n", "phi",
                static_cast<unsigned long long>(grids.phi->activeVoxelCount()));
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    Options opts;
    if (const auto code = parseArgs(argc, argv, opts)) return *code;

    const auto start = std::chrono::steady_clock::now();
    openvdb::initialize();
    if (opts.kind == "fire") return runFire(opts, start);

    auto grid = makeGrid<openvdb::FloatGrid>("density", 0.0f, opts);
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);

    float maxDensity = 0.0f;
    if (opts.kind == "plume")
        fillGrid(PlumeField(opts.seed, opts.frame, opts.res), opts.res, *grid, maxDensity);
    else
        fillGrid(ManholeField(opts.seed, opts.frame, opts.frames, opts.res), opts.res, *grid,
                 maxDensity);

    openvdb::GridCPtrVec grids{grid};
    if (opts.kind == "manhole") {
        // Velocity where the smoke is and a few voxels around it (a lookup advected back from
        // just outside the smoke must find the way in), in the file's units per second.
        const ManholeField field(opts.seed, opts.frame, opts.frames, opts.res);
        auto velocity = makeGrid<openvdb::Vec3SGrid>("velocity", Vec3(0.0f), opts);
        velocity->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
        velocity->tree().topologyUnion(grid->tree());
        openvdb::tools::dilateActiveValues(velocity->tree(), 3, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                           openvdb::tools::IGNORE_TILES);
        const float inv = 1.0f / static_cast<float>(opts.res);
        for (auto v = velocity->beginValueOn(); v; ++v) {
            const openvdb::Coord c = v.getCoord();
            const Vec3 p((static_cast<float>(c.x()) + 0.5f) * inv,
                         (static_cast<float>(c.y()) + 0.5f) * inv,
                         (static_cast<float>(c.z()) + 0.5f) * inv);
            v.setValue(field.velocity(p) * opts.fps);
        }
        grids.push_back(velocity);
    }
    if (!writeGrids(grids, opts.out)) return kExitFailure;

    std::printf("make_smoke: wrote %s grid 'density' to %s (res %d, frame %d/%d, seed %llu): "
                "%llu voxels, max density %.4f, %.2f s\n",
                opts.kind.c_str(), opts.out.c_str(), opts.res, opts.frame, opts.frames,
                static_cast<unsigned long long>(opts.seed),
                static_cast<unsigned long long>(grid->activeVoxelCount()), maxDensity,
                secondsSince(start));
    return 0;
}
