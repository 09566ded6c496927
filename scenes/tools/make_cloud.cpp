// make_cloud: writes a procedural cumulus cloud as an OpenVDB FloatGrid "density", the size of
// the Disney (WDAS) cloud at half resolution, so scenes and benchmarks can use a production-size
// sparse volume without shipping one.
//
// The shape is a union of a few dozen ellipsoidal puffs in tiers (wide flat ones at the base,
// rounder ones towering above), cut by a flat base, smoothly blended, warped by low-frequency
// noise and displaced by billowy (cauliflower) noise. Density rises from 0 at that surface to
// about 1 a few dozen voxels inside and varies gently within.
//
// Space: the shape is defined in "cloud units", which are voxels of the full-size cloud
// (--scale 1): x in [-500, 500), y in [0, 680), z in [-612.5, 612.5). At --scale s the grid has
// s times as many voxels per axis and voxel (i, j, k) samples the point ((i, j, k) + 0.5) / s,
// so every scale has the same shape. The grid's index-to-world transform puts that point at
// ((i, j, k) + 0.5) * voxel size: the cloud's base is centred on the world origin, Y up.
//
// Only voxels inside the cloud are active (background 0). The grid is built leaf block by leaf
// block (8^3 voxels): a block the shape provably cannot reach is skipped without evaluating any
// voxel, so the 833 M-voxel box is never filled; blocks are built in parallel.

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "vdb_output.h"

namespace {

using Vec3 = openvdb::Vec3f;
using LeafT = openvdb::FloatTree::LeafNodeType;

constexpr int kExitFailure = 1;
constexpr int kExitBadArgs = 2;

// The full-size cloud's box in cloud units (voxels at --scale 1): WDAS's cloud at half
// resolution is about 1000 x 680 x 1225 voxels.
constexpr std::array<float, 3> kFullSize{1000.0f, 680.0f, 1225.0f};

// Below this a voxel is left inactive: it would only make the tree less sparse.
constexpr float kMinDensity = 1e-3f;

// ---------------------------------------------------------------------------------------------
// Deterministic randomness and noise.

// splitmix64: every number comes from the seed through integer arithmetic, so the same seed
// gives the same cloud with any compiler and standard library (std:: distributions do not).
uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

class Rng {
public:
    explicit Rng(uint64_t seed) : state_(seed) {}
    uint64_t next() { return mix64(state_ += 0x9E3779B97F4A7C15ull); }
    // Uniform in [0, 1): the top 24 bits, exactly representable as a float.
    float uniform() { return static_cast<float>(next() >> 40) * 0x1p-24f; }
    float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }

private:
    uint64_t state_;
};

float smoothstep(float e0, float e1, float x) {
    const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

// Gradient noise whose lattice gradients come from hashing the lattice point with the seed, so
// it has no period (a permutation table repeats every 256 cells, which a 1225-voxel cloud with
// 10-voxel detail would reach). Output is within about [-1, 1]; callers clamp where a bound
// matters.
class Noise {
public:
    explicit Noise(uint64_t seed) : seed_(mix64(seed ^ 0xC10D5EEDull)) {}

    float operator()(const Vec3& p) const {
        const float fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
        const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy),
                   iz = static_cast<int64_t>(fz);
        const float x = p.x() - fx, y = p.y() - fy, z = p.z() - fz;
        const float u = fade(x), v = fade(y), w = fade(z);
        float c[2][2][2];
        for (int dz = 0; dz < 2; ++dz)
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx)
                    c[dz][dy][dx] = corner(ix + dx, iy + dy, iz + dz, x - float(dx), y - float(dy),
                                           z - float(dz));
        const auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
        return lerp(lerp(lerp(c[0][0][0], c[0][0][1], u), lerp(c[0][1][0], c[0][1][1], u), v),
                    lerp(lerp(c[1][0][0], c[1][0][1], u), lerp(c[1][1][0], c[1][1][1], u), v), w);
    }

    // Sum of octaves, normalised by the amplitude sum so it keeps one octave's range. Each
    // octave is rotated-ish by an odd lacunarity and an offset so the lattices never align.
    float fbm(Vec3 p, int octaves) const {
        float sum = 0.0f, amp = 1.0f, norm = 0.0f;
        for (int o = 0; o < octaves; ++o) {
            sum += amp * (*this)(p);
            norm += amp;
            amp *= 0.5f;
            p = Vec3(p.z(), p.x(), p.y()) * 2.07f + Vec3(13.7f, 3.1f, 29.3f);
        }
        return sum / norm;
    }

    // Octaves of 2|n| - 1: rounded bulges separated by sharp creases where the noise crosses
    // zero, the cauliflower surface of a cumulus.
    float billow(Vec3 p, int octaves) const {
        float sum = 0.0f, amp = 1.0f, norm = 0.0f;
        for (int o = 0; o < octaves; ++o) {
            sum += amp * (2.0f * std::abs((*this)(p)) - 1.0f);
            norm += amp;
            amp *= 0.5f;
            p = Vec3(p.y(), p.z(), p.x()) * 2.03f + Vec3(7.9f, 19.3f, 2.9f);
        }
        return sum / norm;
    }

private:
    static float fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }

    float corner(int64_t ix, int64_t iy, int64_t iz, float x, float y, float z) const {
        const uint64_t h = mix64(seed_ ^ (static_cast<uint64_t>(ix) * 0x9E3779B97F4A7C15ull) ^
                                 (static_cast<uint64_t>(iy) * 0xC2B2AE3D27D4EB4Full) ^
                                 (static_cast<uint64_t>(iz) * 0x165667B19E3779F9ull));
        // One of the 12 edge directions of a cube: no axis is favoured.
        switch ((h >> 32) % 12) {
        case 0:
            return x + y;
        case 1:
            return x - y;
        case 2:
            return -x + y;
        case 3:
            return -x - y;
        case 4:
            return x + z;
        case 5:
            return x - z;
        case 6:
            return -x + z;
        case 7:
            return -x - z;
        case 8:
            return y + z;
        case 9:
            return y - z;
        case 10:
            return -y + z;
        default:
            return -y - z;
        }
    }

    uint64_t seed_;
};

// ---------------------------------------------------------------------------------------------
// The cloud's shape, in cloud units.

// An ellipsoid whose "distance" (|q / r| - 1) * min(r) is negative inside. It changes by at most
// one per unit moved (its gradient is at most 1 / min(r) before the factor), which is what makes
// the block bounds below hold.
struct Puff {
    Vec3 centre;
    Vec3 invRadius;
    float minRadius = 1.0f;

    float distance(const Vec3& p) const {
        const Vec3 q = (p - centre) * invRadius;
        return (q.length() - 1.0f) * minRadius;
    }
};

// Shape parameters, in cloud units. The warp and the displacement are each bounded (the warp
// vector is clamped to the unit ball, the billows to [-1, 1]), so the displaced surface stays
// within kWarp + kDisplacement of the smooth one.
constexpr float kBlend = 15.0f;     // smooth-union width between puffs
constexpr float kBaseBlend = 30.0f; // rounding where the puffs meet the flat base
constexpr float kBaseY = 40.0f;     // the flat base
constexpr float kWarp = 28.0f;      // largest move of the low-frequency warp
constexpr float kWarpWavelength = 360.0f;
constexpr float kDisplacement = 50.0f; // amplitude of the billowy displacement
constexpr float kBillowWavelength = 190.0f;
constexpr int kBillowOctaves = 5;
constexpr float kEdge = 15.0f; // depth over which density rises from 0 to full
constexpr float kInnerWavelength = 110.0f;
// Puffs whose distance exceeds the nearest one's by this much add less than e^-9 of kBlend to
// the smooth union: they are left out of the sum (the error is far below a voxel).
constexpr float kBlendCutoff = 9.0f * kBlend;

constexpr size_t kMaxPuffs = 96;

class CloudShape {
public:
    CloudShape(uint64_t seed, const std::array<float, 3>& lo, const std::array<float, 3>& hi)
        : noise_(seed), lo_(lo), hi_(hi) {
        layOutPuffs(seed);
    }

    // The smooth, undisplaced field at p, using the given puffs: a log-sum-exp smooth union
    // (symmetric, so leaving out far puffs changes nothing visible, and 1-Lipschitz like each
    // puff) intersected with the half-space above the base.
    float smoothField(const Vec3& p, const std::vector<int>& puffs) const {
        std::array<float, kMaxPuffs> d;
        float m = std::numeric_limits<float>::max();
        for (size_t n = 0; n < puffs.size(); ++n) {
            d[n] = puffs_[puffs[n]].distance(p);
            m = std::min(m, d[n]);
        }
        float sum = 0.0f;
        for (size_t n = 0; n < puffs.size(); ++n)
            if (d[n] - m < kBlendCutoff) sum += std::exp((m - d[n]) / kBlend);
        const float body = m - kBlend * std::log(sum);
        // Smooth maximum of body and the base plane's distance (a convex blend of the two, so
        // it too moves by at most one per unit).
        const float base = kBaseY - p.y();
        const float h = std::clamp(0.5f + 0.5f * (body - base) / kBaseBlend, 0.0f, 1.0f);
        return base + h * (body - base) + kBaseBlend * h * (1.0f - h);
    }

    // The displaced field (negative inside) at p: the smooth field at the warped point, pushed
    // out by billows that are weaker near the base, so the base stays flat-ish and the top is
    // cauliflower. Where the billows cannot change the answer (surely outside, or surely deeper
    // than the density ramp) they are not evaluated.
    float displacedField(const Vec3& p, const std::vector<int>& puffs) const {
        const Vec3 q = p * (1.0f / kWarpWavelength);
        Vec3 w(noise_.fbm(q, 2), noise_.fbm(q + Vec3(41.3f, 7.1f, 23.9f), 2),
               noise_.fbm(q + Vec3(-17.7f, 31.9f, 5.3f), 2));
        // Clamped to the unit ball, so the warp moves points by at most kWarp.
        const float len2 = w.lengthSqr();
        if (len2 > 1.0f) w *= 1.0f / std::sqrt(len2);
        const float f = smoothField(p + w * kWarp, puffs);
        const float amp = displacementAt(p.y());
        if (f - amp > 0.0f) return f - amp;
        if (f + amp < -kEdge) return f + amp;
        // Billow noise sits mostly in [-0.9, -0.05] (mean -0.55, measured): centred and
        // stretched to about [-1, 1], then clamped so amp bounds the displacement.
        const float b = std::clamp(
            (noise_.billow(p * (1.0f / kBillowWavelength), kBillowOctaves) + 0.5f) * 2.0f, -1.0f,
            1.0f);
        return f - amp * b;
    }

    // The displacement's amplitude at height y: a quarter at the base, growing with height and
    // never falling as y rises (the block bounds use that).
    static float displacementAt(float y) {
        return kDisplacement * (0.25f + 0.75f * smoothstep(kBaseY, kBaseY + 220.0f, y));
    }

    // Density from the displaced field: 0 at the surface, rising over kEdge, with gentle
    // internal variation (real clouds are not uniformly dense).
    float density(float field, const Vec3& p) const {
        const float edge = smoothstep(0.0f, kEdge, -field);
        if (edge <= 0.0f) return 0.0f;
        const float inner = noise_.fbm(p * (1.0f / kInnerWavelength) + Vec3(3.3f, 9.1f, 1.7f), 3);
        return edge * (0.8f + 0.25f * std::clamp(inner, -1.0f, 1.0f));
    }

    // Signed distance to the grid's box (negative inside): the shape is intersected with it so a
    // rare bulge past the box is flattened there, never cut off with density left at the face.
    float boxField(const Vec3& p) const {
        float d = -std::numeric_limits<float>::max();
        for (int a = 0; a < 3; ++a) d = std::max(d, std::max(lo_[a] - p[a], p[a] - hi_[a]));
        return d;
    }

    const std::vector<Puff>& puffs() const { return puffs_; }

private:
    void addPuff(const Vec3& centre, const Vec3& radii) {
        if (puffs_.size() == kMaxPuffs) return;
        Puff p;
        p.centre = centre;
        p.invRadius = Vec3(1.0f / radii.x(), 1.0f / radii.y(), 1.0f / radii.z());
        p.minRadius = std::min({radii.x(), radii.y(), radii.z()});
        puffs_.push_back(p);
    }

    // A cumulus: a wide layer of flat puffs over the base, and a few towers of rounder puffs
    // that shrink as they rise, one of them the tallest, each lumpy with smaller puffs on its
    // flanks. Then the layout is stretched per axis to fill the box, less the margin its
    // displacement is expected to use.
    void layOutPuffs(uint64_t seed) {
        Rng rng(seed ^ 0xC0FFEE5EEDull);
        const auto inEllipse = [&](float rx, float rz) {
            // Uniform over the ellipse's area.
            const float a = rng.uniform(0.0f, 6.2831853f), r = std::sqrt(rng.uniform());
            return std::pair<float, float>(r * std::cos(a) * rx, r * std::sin(a) * rz);
        };
        for (int n = 0; n < 12; ++n) {
            const auto [x, z] = inEllipse(320.0f, 430.0f);
            const float r = rng.uniform(150.0f, 230.0f), stretch = rng.uniform(0.85f, 1.2f);
            addPuff(Vec3(x, rng.uniform(110.0f, 160.0f), z),
                    Vec3(r * stretch, r * rng.uniform(0.45f, 0.6f), r / stretch));
        }
        const int towers = 3 + static_cast<int>(rng.next() % 2);
        for (int t = 0; t < towers; ++t) {
            const auto [tx, tz] = inEllipse(190.0f, 270.0f);
            const float top = t == 0 ? 600.0f : rng.uniform(360.0f, 520.0f);
            // Puffs every ~90 units up the tower, radius shrinking from ~190 to ~95.
            for (float y = 200.0f; y < top - 60.0f; y += rng.uniform(75.0f, 105.0f)) {
                const float rise = (y - 200.0f) / std::max(top - 260.0f, 1.0f);
                const float r = (190.0f - 95.0f * rise) * rng.uniform(0.85f, 1.15f);
                const auto [jx, jz] = inEllipse(0.3f * r, 0.3f * r);
                const Vec3 c(tx + jx, y, tz + jz);
                addPuff(c, Vec3(r, r * rng.uniform(0.8f, 0.95f), r) * rng.uniform(0.9f, 1.1f));
                // Flank puffs make the tower's sides lumpy rather than a smooth column.
                const int flanks = 1 + static_cast<int>(rng.next() % 2);
                for (int f = 0; f < flanks; ++f) {
                    const float a = rng.uniform(0.0f, 6.2831853f);
                    const float fr = r * rng.uniform(0.45f, 0.7f);
                    const float off = r * rng.uniform(0.6f, 0.85f);
                    addPuff(c + Vec3(std::cos(a) * off, rng.uniform(-0.3f, 0.3f) * r,
                                     std::sin(a) * off),
                            Vec3(fr, fr * 0.9f, fr));
                }
            }
            // The dome that caps the tower.
            const float rc = rng.uniform(85.0f, 110.0f);
            addPuff(Vec3(tx, top - rc * 0.9f, tz), Vec3(rc, rc * 0.9f, rc));
        }
        // Stretch x and z about the middle, and y above the base, so the puffs' extent plus an
        // expected bulge reaches the box.
        constexpr float kMargin = 0.4f * (kDisplacement + kWarp);
        Vec3 pmin(std::numeric_limits<float>::max()), pmax(-std::numeric_limits<float>::max());
        for (const Puff& p : puffs_) {
            const Vec3 r(1.0f / p.invRadius.x(), 1.0f / p.invRadius.y(), 1.0f / p.invRadius.z());
            pmin = openvdb::math::minComponent(pmin, p.centre - r);
            pmax = openvdb::math::maxComponent(pmax, p.centre + r);
        }
        Vec3 scale, offset;
        for (int a = 0; a < 3; ++a) {
            const float from0 = a == 1 ? kBaseY : pmin[a];
            const float to0 = a == 1 ? kBaseY : lo_[a] + kMargin;
            scale[a] = (hi_[a] - kMargin - to0) / (pmax[a] - from0);
            offset[a] = to0 - from0 * scale[a];
        }
        for (Puff& p : puffs_) {
            const Vec3 r(1.0f / p.invRadius.x(), 1.0f / p.invRadius.y(), 1.0f / p.invRadius.z());
            const Vec3 radii = r * scale;
            p.centre = p.centre * scale + offset;
            p.invRadius = Vec3(1.0f / radii.x(), 1.0f / radii.y(), 1.0f / radii.z());
            p.minRadius = std::min({radii.x(), radii.y(), radii.z()});
        }
    }

    Noise noise_;
    std::array<float, 3> lo_, hi_;
    std::vector<Puff> puffs_;
};

// ---------------------------------------------------------------------------------------------
// Building the grid block by block.

struct Options {
    std::string out;
    uint64_t seed = 1;
    float scale = 1.0f;
    double voxelSize = 1.0;
    int threads = 0; // 0: all cores
};

// The voxel index box at this scale: the full size times the scale, centred in x and z, the
// base at j = 0.
struct IndexBox {
    openvdb::Coord lo, hi; // inclusive
};

IndexBox indexBox(float scale) {
    IndexBox box;
    for (int a = 0; a < 3; ++a) {
        const int n = std::max(1, static_cast<int>(std::lround(kFullSize[a] * scale)));
        box.lo[a] = a == 1 ? 0 : -(n / 2);
        box.hi[a] = box.lo[a] + n - 1;
    }
    return box;
}

// What one block needs from the shape: the puffs that can matter to it, or that it is outside
// the cloud (skipped) or wholly deep inside (no surface to evaluate).
enum class BlockKind { Outside, Surface, Interior };

class BlockBuilder {
public:
    BlockBuilder(const CloudShape& shape, float scale) : shape_(shape), scale_(scale) {
        // Voxel centres of a block are within 3.5 * sqrt(3) voxels of its middle.
        halfDiagonal_ = 3.5f * std::sqrt(3.0f) / scale;
    }

    // Builds the leaf at `origin`, or returns null if no voxel in it has density.
    std::unique_ptr<LeafT> build(const openvdb::Coord& origin, std::vector<int>& puffs,
                                 std::vector<int>& all, uint64_t& evaluated) const {
        const Vec3 middle = toCloud(origin, 3.5f);
        const BlockKind kind = classify(middle, puffs, all);
        if (kind == BlockKind::Outside) return nullptr;

        auto leaf = std::make_unique<LeafT>(origin, 0.0f, false);
        bool any = false;
        for (int i = 0; i < 8; ++i)
            for (int j = 0; j < 8; ++j)
                for (int k = 0; k < 8; ++k) {
                    const Vec3 p = toCloud(origin + openvdb::Coord(i, j, k), 0.0f);
                    const float field =
                        kind == BlockKind::Interior
                            ? -std::numeric_limits<float>::max()
                            : std::max(shape_.displacedField(p, puffs), shape_.boxField(p));
                    const float v = shape_.density(field, p);
                    if (v > kMinDensity) {
                        leaf->setValueOn(LeafT::coordToOffset(openvdb::Coord(i, j, k)), v);
                        any = true;
                    }
                }
        evaluated += 512;
        return any ? std::move(leaf) : nullptr;
    }

private:
    // The cloud-unit point sampled by voxel ijk (plus `offset` voxels on each axis).
    Vec3 toCloud(const openvdb::Coord& ijk, float offset) const {
        return Vec3(static_cast<float>(ijk.x()) + 0.5f + offset,
                    static_cast<float>(ijk.y()) + 0.5f + offset,
                    static_cast<float>(ijk.z()) + 0.5f + offset) /
               scale_;
    }

    // The smooth field moves by at most one cloud unit per unit (every piece is 1-Lipschitz),
    // the warp moves its argument by at most kWarp and the displacement adds at most
    // the displacement at the block's top, so the displaced field over the block is within
    // `reach` of the smooth field at the block's middle.
    BlockKind classify(const Vec3& middle, std::vector<int>& puffs, std::vector<int>& all) const {
        const float reach =
            halfDiagonal_ + kWarp + CloudShape::displacementAt(middle.y() + halfDiagonal_);
        const float centre = shape_.smoothField(middle, all);
        if (centre - reach > 0.0f) return BlockKind::Outside;
        const float box = shape_.boxField(middle);
        if (box - halfDiagonal_ > 0.0f) return BlockKind::Outside;
        if (centre + reach < -kEdge && box + halfDiagonal_ < -kEdge) return BlockKind::Interior;

        // The warped points of the block are within halfDiagonal_ + kWarp of its middle:
        // keep every puff that could come within kBlendCutoff of the nearest one there.
        const float spread = halfDiagonal_ + kWarp;
        const auto& list = shape_.puffs();
        float nearest = std::numeric_limits<float>::max();
        for (const Puff& p : list) nearest = std::min(nearest, p.distance(middle));
        puffs.clear();
        for (int i = 0; i < static_cast<int>(list.size()); ++i)
            if (list[i].distance(middle) - spread <= nearest + spread + kBlendCutoff)
                puffs.push_back(i);
        return BlockKind::Surface;
    }

    const CloudShape& shape_;
    float scale_;
    float halfDiagonal_;
};

struct BuildResult {
    openvdb::FloatGrid::Ptr grid;
    uint64_t blocks = 0, blocksEvaluated = 0;
};

BuildResult buildGrid(const CloudShape& shape, const IndexBox& box, float scale) {
    // Block origins covering the box, in a fixed order.
    std::vector<openvdb::Coord> origins;
    const auto first = [](int v) { return v & ~7; }; // rounds down, negatives included
    for (int x = first(box.lo.x()); x <= box.hi.x(); x += 8)
        for (int y = first(box.lo.y()); y <= box.hi.y(); y += 8)
            for (int z = first(box.lo.z()); z <= box.hi.z(); z += 8) origins.emplace_back(x, y, z);

    const BlockBuilder builder(shape, scale);
    struct Local {
        std::vector<std::unique_ptr<LeafT>> leaves;
        std::vector<int> puffs, all;
        uint64_t evaluated = 0;
    };
    tbb::enumerable_thread_specific<Local> locals;
    std::vector<int> allPuffs(shape.puffs().size());
    for (int i = 0; i < static_cast<int>(allPuffs.size()); ++i) allPuffs[i] = i;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, origins.size(), 64),
                      [&](const tbb::blocked_range<size_t>& r) {
                          Local& local = locals.local();
                          if (local.all.empty()) local.all = allPuffs;
                          for (size_t n = r.begin(); n != r.end(); ++n) {
                              uint64_t evaluated = 0;
                              auto leaf =
                                  builder.build(origins[n], local.puffs, local.all, evaluated);
                              local.evaluated += evaluated;
                              if (leaf) local.leaves.push_back(std::move(leaf));
                          }
                      });

    // Leaves are disjoint, so which thread built which does not change the tree.
    BuildResult result;
    result.grid = openvdb::FloatGrid::create(0.0f);
    auto& tree = result.grid->tree();
    for (Local& local : locals) {
        for (auto& leaf : local.leaves) tree.addLeaf(leaf.release());
        result.blocksEvaluated += local.evaluated / 512;
    }
    result.blocks = origins.size();
    return result;
}

// ---------------------------------------------------------------------------------------------
// Command line and output.

void printUsage(std::FILE* to) {
    std::fprintf(to,
                 "usage: make_cloud --out FILE.vdb [--seed N] [--scale S] [--voxel-size V] "
                 "[--threads N]\n"
                 "  --scale S       1 = the Disney cloud at half resolution (about 1000 x 680 x "
                 "1225 voxels);\n"
                 "                  0.125 gives about 125 x 85 x 153, the same shape (0.01 .. 2)\n"
                 "  --voxel-size V  world units per voxel (default 1)\n"
                 "  --threads N     worker threads (default: all cores)\n");
}

template <typename T> bool parseValue(std::string_view s, T& out) {
    const auto [end, err] = std::from_chars(s.data(), s.data() + s.size(), out);
    return err == std::errc() && end == s.data() + s.size();
}

std::optional<int> parseArgs(int argc, char** argv, Options& opts) {
    const auto fail = [](const std::string& msg) {
        std::fprintf(stderr, "make_cloud: %s\n", msg.c_str());
        printUsage(stderr);
        return std::optional<int>(kExitBadArgs);
    };
    for (int i = 1; i < argc; ++i) {
        const std::string_view arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            printUsage(stdout);
            return 0;
        }
        if (arg != "--out" && arg != "--seed" && arg != "--scale" && arg != "--voxel-size" &&
            arg != "--threads")
            return fail("unknown argument '" + std::string(arg) + "'");
        // A value that looks like an option means the real value was left out.
        if (i + 1 >= argc || std::string_view(argv[i + 1]).rfind("--", 0) == 0)
            return fail(std::string(arg) + " needs a value");
        const std::string_view value = argv[++i];
        const std::string shown = "'" + std::string(value) + "'";
        if (arg == "--out") {
            if (value.empty()) return fail("--out needs a file name");
            opts.out = value;
        } else if (arg == "--seed") {
            if (!parseValue(value, opts.seed))
                return fail("--seed must be a non-negative integer, got " + shown);
        } else if (arg == "--scale") {
            if (!parseValue(value, opts.scale) || !(opts.scale >= 0.01f && opts.scale <= 2.0f))
                return fail("--scale must be a number in [0.01, 2], got " + shown);
        } else if (arg == "--voxel-size") {
            if (!parseValue(value, opts.voxelSize) ||
                !(opts.voxelSize > 0.0 && opts.voxelSize <= 1e6))
                return fail("--voxel-size must be a number in (0, 1e6], got " + shown);
        } else {
            if (!parseValue(value, opts.threads) || opts.threads < 1 || opts.threads > 1024)
                return fail("--threads must be an integer in [1, 1024], got " + shown);
        }
    }
    if (opts.out.empty()) return fail("--out is required");
    return std::nullopt;
}

bool writeGrid(const openvdb::FloatGrid::Ptr& grid, const std::string& out) {
    // Blosc (LZ4) on top of the active-mask compression: several times faster to write and
    // read than zlib at a similar size.
    return umbra_tools::writeGridsAtomically(
        {grid}, out, "make_cloud", openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
}

using umbra_tools::secondsSince;

} // namespace

int main(int argc, char** argv) {
    Options opts;
    if (const auto code = parseArgs(argc, argv, opts)) return *code;
    std::optional<tbb::global_control> threadLimit;
    if (opts.threads > 0)
        threadLimit.emplace(tbb::global_control::max_allowed_parallelism,
                            static_cast<size_t>(opts.threads));

    const auto start = std::chrono::steady_clock::now();
    openvdb::initialize();

    // The box in cloud units is the index box's voxels, so the shape fits the grid exactly.
    const IndexBox box = indexBox(opts.scale);
    std::array<float, 3> lo, hi;
    for (int a = 0; a < 3; ++a) {
        lo[a] = static_cast<float>(box.lo[a]) / opts.scale;
        hi[a] = static_cast<float>(box.hi[a] + 1) / opts.scale;
    }
    const CloudShape shape(opts.seed, lo, hi);
    BuildResult built = buildGrid(shape, box, opts.scale);
    const double buildSeconds = secondsSince(start);

    auto& grid = *built.grid;
    grid.setName("density");
    grid.setGridClass(openvdb::GRID_FOG_VOLUME);
    // Voxel ijk's value sits at index point ijk; the half-voxel shift puts it where it was
    // sampled, ((i, j, k) + 0.5) * voxel size, so every scale lands on the same world shape.
    auto transform = openvdb::math::Transform::createLinearTransform(opts.voxelSize);
    transform->postTranslate(openvdb::Vec3d(0.5 * opts.voxelSize));
    grid.setTransform(transform);
    // Half floats halve the file; density needs no more than 11 bits of mantissa.
    grid.setSaveFloatAsHalf(true);
    grid.insertMeta("umbra_kind", openvdb::StringMetadata("cloud"));
    grid.insertMeta("umbra_seed", openvdb::Int64Metadata(static_cast<int64_t>(opts.seed)));
    grid.insertMeta("umbra_scale", openvdb::FloatMetadata(opts.scale));

    const float vmax = openvdb::tools::minMax(grid.tree()).max();
    const openvdb::CoordBBox bbox = grid.evalActiveVoxelBoundingBox();
    const uint64_t active = grid.activeVoxelCount();

    const auto writeStart = std::chrono::steady_clock::now();
    if (!writeGrid(built.grid, opts.out)) return kExitFailure;
    const double writeSeconds = secondsSince(writeStart);

    std::error_code ec;
    const auto bytes = std::filesystem::file_size(opts.out, ec);
    const openvdb::Coord dim = bbox.dim();
    std::printf("make_cloud: wrote grid 'density' to %s (seed %llu, scale %g, voxel size %g)\n",
                opts.out.c_str(), static_cast<unsigned long long>(opts.seed), opts.scale,
                opts.voxelSize);
    std::printf("  shape           %zu puffs\n", shape.puffs().size());
    std::printf("  active voxels   %llu (%.1f%% of the %d x %d x %d box), density max %.3f\n",
                static_cast<unsigned long long>(active),
                100.0 * static_cast<double>(active) /
                    (double(box.hi.x() - box.lo.x() + 1) * double(box.hi.y() - box.lo.y() + 1) *
                     double(box.hi.z() - box.lo.z() + 1)),
                box.hi.x() - box.lo.x() + 1, box.hi.y() - box.lo.y() + 1,
                box.hi.z() - box.lo.z() + 1, vmax);
    std::printf("  active bbox     [%d, %d, %d] .. [%d, %d, %d]: %d x %d x %d voxels\n",
                bbox.min().x(), bbox.min().y(), bbox.min().z(), bbox.max().x(), bbox.max().y(),
                bbox.max().z(), dim.x(), dim.y(), dim.z());
    std::printf("  blocks          %llu of %llu evaluated, %llu leaves stored\n",
                static_cast<unsigned long long>(built.blocksEvaluated),
                static_cast<unsigned long long>(built.blocks),
                static_cast<unsigned long long>(grid.tree().leafCount()));
    std::printf("  time            %.2f s build, %.2f s write\n", buildSeconds, writeSeconds);
    if (!ec) std::printf("  file size       %.1f MB\n", static_cast<double>(bytes) / 1e6);
    return 0;
}
