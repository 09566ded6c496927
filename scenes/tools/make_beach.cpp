// make_beach: writes a BEACH-like production scene (scenes/beach/README.md): an island
// heightfield, a few procedural plants instanced tens of thousands of times, a million grass
// blades as instanced curves, a sea, a sun and sky, and three clouds (one OpenVDB file from
// make_cloud, placed three times) whose shadows drift over the island and are the scene's
// shadow casters. It exists so the renderer can be measured on a scene of production size
// (67 M instanced triangles, 1 M curves, a 1000 x 680 x 1225-voxel cloud) that is generated, not
// shipped.
//
// Units are metres, Y up, sea level at y = 0. Everything is derived from --seed through
// splitmix64 hashing, so the same seed writes the same files on any platform.

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace {

namespace fs = std::filesystem;

constexpr int kExitFailure = 1;
constexpr int kExitBadArgs = 2;
constexpr float kPi = 3.14159265f;

// ---------------------------------------------------------------------------------------------
// Small vector maths.

struct V3 {
    float x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
V3 operator-(V3 a, V3 b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
V3 operator*(V3 a, float s) {
    return {a.x * s, a.y * s, a.z * s};
}
float dot(V3 a, V3 b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
V3 cross(V3 a, V3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
float length(V3 a) {
    return std::sqrt(dot(a, a));
}
V3 normalize(V3 a) {
    const float l = length(a);
    return l > 0 ? a * (1.0f / l) : V3{0, 1, 0};
}
// Any unit vector perpendicular to a unit vector.
V3 perpendicular(V3 n) {
    return normalize(std::abs(n.y) < 0.9f ? cross(n, V3{0, 1, 0}) : cross(n, V3{1, 0, 0}));
}
// Rotates v about the unit axis by `angle` radians (Rodrigues).
V3 rotate(V3 v, V3 axis, float angle) {
    const float c = std::cos(angle), s = std::sin(angle);
    return v * c + cross(axis, v) * s + axis * (dot(axis, v) * (1 - c));
}
float smoothstep(float e0, float e1, float x) {
    const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
    return t * t * (3 - 2 * t);
}

// ---------------------------------------------------------------------------------------------
// Deterministic randomness and noise.

// splitmix64's finaliser: the whole scene follows from the seed by integer arithmetic (std::
// distributions differ between standard libraries).
uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

class Rng {
public:
    explicit Rng(uint64_t seed) : state_(mix64(seed)) {}
    uint64_t next() { return mix64(state_ += 0x9E3779B97F4A7C15ull); }
    float uniform() { return static_cast<float>(next() >> 40) * 0x1p-24f; }
    float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
    // A separate stream, so adding draws to one generator does not change another's.
    Rng split(uint64_t salt) { return Rng(next() ^ mix64(salt)); }

private:
    uint64_t state_;
};

// Value noise on an integer lattice with quintic interpolation: lattice values come from hashing
// the lattice point with the seed, so the field has no period. Range [-1, 1].
class Noise {
public:
    explicit Noise(uint64_t seed) : seed_(mix64(seed ^ 0xBEAC4ull)) {}

    float operator()(V3 p) const {
        const float fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
        const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy),
                   iz = static_cast<int64_t>(fz);
        const float u = fade(p.x - fx), v = fade(p.y - fy), w = fade(p.z - fz);
        const auto at = [&](int dx, int dy, int dz) { return lattice(ix + dx, iy + dy, iz + dz); };
        const auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
        return lerp(lerp(lerp(at(0, 0, 0), at(1, 0, 0), u), lerp(at(0, 1, 0), at(1, 1, 0), u), v),
                    lerp(lerp(at(0, 0, 1), at(1, 0, 1), u), lerp(at(0, 1, 1), at(1, 1, 1), u), v),
                    w);
    }

    float fbm(V3 p, int octaves) const {
        float sum = 0, amp = 1, norm = 0;
        for (int o = 0; o < octaves; ++o) {
            sum += amp * (*this)(p);
            norm += amp;
            amp *= 0.5f;
            p = V3{p.z, p.x, p.y} * 2.03f + V3{11.3f, 4.7f, 17.9f};
        }
        return sum / norm;
    }

    // The plane y = 0 of the 3D field, for maps over the ground.
    float fbm2(float x, float z, int octaves) const { return fbm(V3{x, 0.37f, z}, octaves); }

private:
    static float fade(float t) { return t * t * t * (t * (t * 6 - 15) + 10); }

    float lattice(int64_t x, int64_t y, int64_t z) const {
        const uint64_t h = mix64(seed_ ^ (static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull) ^
                                 (static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full) ^
                                 (static_cast<uint64_t>(z) * 0x165667B19E3779F9ull));
        return static_cast<float>(h >> 40) * 0x1p-23f - 1.0f;
    }

    uint64_t seed_;
};

// ---------------------------------------------------------------------------------------------
// Triangle meshes and their files.

struct Mesh {
    std::vector<V3> points;
    std::vector<std::array<uint32_t, 3>> triangles;

    uint32_t add(V3 p) {
        points.push_back(p);
        return static_cast<uint32_t>(points.size() - 1);
    }
    void triangle(uint32_t a, uint32_t b, uint32_t c) { triangles.push_back({a, b, c}); }
    void quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
        triangle(a, b, c);
        triangle(a, c, d);
    }

    // Area-weighted vertex normals: smooth shading across each part, whose vertices are not
    // shared with other parts, so leaves stay distinct from stems.
    std::vector<V3> normals() const {
        std::vector<V3> n(points.size());
        for (const auto& t : triangles) {
            const V3 f = cross(points[t[1]] - points[t[0]], points[t[2]] - points[t[0]]);
            for (uint32_t v : t) n[v] = n[v] + f;
        }
        for (V3& v : n) v = normalize(v);
        return n;
    }
};

// Little-endian bytes whatever the host's order, as the PLY header promises.
void putU32(std::string& out, uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void putF32(std::string& out, float f) {
    uint32_t v;
    std::memcpy(&v, &f, 4);
    putU32(out, v);
}

// Written beside the target and renamed, so a reader never sees a partial file.
bool writeFile(const fs::path& path, const std::string& bytes) {
    const fs::path tmp = path.string() + ".tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) {
        std::fprintf(stderr, "make_beach: cannot write %s: %s\n", tmp.c_str(),
                     std::strerror(errno));
        return false;
    }
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    if (std::fclose(f) != 0 || !ok) {
        std::fprintf(stderr, "make_beach: cannot write %s\n", tmp.c_str());
        std::remove(tmp.c_str());
        return false;
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        std::fprintf(stderr, "make_beach: cannot rename %s: %s\n", tmp.c_str(),
                     ec.message().c_str());
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

// Binary little-endian PLY with positions, vertex normals and triangles.
std::string plyBytes(const Mesh& mesh, const std::vector<V3>& normals) {
    std::string out = "ply\nformat binary_little_endian 1.0\ncomment made by make_beach\n";
    out += "element vertex " + std::to_string(mesh.points.size()) + "\n";
    out += "property float x\nproperty float y\nproperty float z\n";
    out += "property float nx\nproperty float ny\nproperty float nz\n";
    out += "element face " + std::to_string(mesh.triangles.size()) + "\n";
    out += "property list uchar uint vertex_indices\nend_header\n";
    out.reserve(out.size() + mesh.points.size() * 24 + mesh.triangles.size() * 13);
    for (size_t i = 0; i < mesh.points.size(); ++i) {
        for (float v : {mesh.points[i].x, mesh.points[i].y, mesh.points[i].z, normals[i].x,
                        normals[i].y, normals[i].z})
            putF32(out, v);
    }
    for (const auto& t : mesh.triangles) {
        out.push_back(3);
        for (uint32_t v : t) putU32(out, v);
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Mesh parts shared by the plants.

// A tube along `path` with the given radius at each point: rings of `sides` vertices oriented by
// parallel transport, so the tube does not twist where the path bends.
void tube(Mesh& m, const std::vector<V3>& path, const std::vector<float>& radius, int sides) {
    const size_t n = path.size();
    V3 tangent = normalize(path[1] - path[0]);
    V3 side = perpendicular(tangent);
    std::vector<uint32_t> prev;
    for (size_t i = 0; i < n; ++i) {
        const V3 t = normalize(i + 1 < n ? path[i + 1] - path[i] : path[i] - path[i - 1]);
        // Carry the frame to the new tangent by the smallest rotation.
        const V3 axis = cross(tangent, t);
        const float s = length(axis);
        if (s > 1e-6f) side = rotate(side, axis * (1.0f / s), std::asin(std::min(s, 1.0f)));
        side = normalize(side - t * dot(side, t));
        tangent = t;
        const V3 up = cross(t, side);
        std::vector<uint32_t> ring(static_cast<size_t>(sides));
        for (int k = 0; k < sides; ++k) {
            const float a = 2 * kPi * static_cast<float>(k) / static_cast<float>(sides);
            ring[static_cast<size_t>(k)] =
                m.add(path[i] + (side * std::cos(a) + up * std::sin(a)) * radius[i]);
        }
        if (!prev.empty())
            for (int k = 0; k < sides; ++k) {
                const auto a = static_cast<size_t>(k), b = static_cast<size_t>((k + 1) % sides);
                m.quad(prev[a], prev[b], ring[b], ring[a]);
            }
        prev = std::move(ring);
    }
}

// A leaf blade from `base` along `dir`, `width(t)` wide across `side` (t from 0 at the base to
// 1 at the tip), curling by `curl` (radians over its length, about `side`) and folded along its
// midrib by `fold` (the midrib raised by fold * width along the blade's normal): `segments`
// steps, two triangles per half-blade per step.
void blade(Mesh& m, V3 base, V3 dir, V3 side, float len, const std::function<float(float)>& width,
           float curl, float fold, int segments) {
    V3 p = base, d = normalize(dir);
    side = normalize(side - d * dot(side, d));
    const float step = len / static_cast<float>(segments);
    uint32_t pl = 0, pc = 0, pr = 0;
    for (int s = 0; s <= segments; ++s) {
        const float t = static_cast<float>(s) / static_cast<float>(segments);
        const float w = 0.5f * width(t);
        const V3 normal = cross(side, d);
        const uint32_t l = m.add(p - side * w), c = m.add(p + normal * (fold * w)),
                       r = m.add(p + side * w);
        if (s > 0) {
            m.quad(pl, pc, c, l);
            m.quad(pc, pr, r, c);
        }
        pl = l, pc = c, pr = r;
        p = p + d * step;
        d = normalize(rotate(d, side, curl / static_cast<float>(segments)));
    }
}

// ---------------------------------------------------------------------------------------------
// The plants, in object space: the base at the origin, Y up, metres.

// A coconut palm's trunk: 9 m, leaning and curving, tapering, with the ring scars of old fronds.
Mesh palmTrunk() {
    Mesh m;
    constexpr int kRings = 45;
    std::vector<V3> path;
    std::vector<float> radius;
    for (int i = 0; i < kRings; ++i) {
        const float t = static_cast<float>(i) / (kRings - 1);
        path.push_back(V3{1.6f * t * t, 9.0f * t, 0.1f * std::sin(3.0f * t)});
        const float scars = 0.012f * std::abs(std::sin(kPi * 0.5f * static_cast<float>(i)));
        radius.push_back(0.23f - 0.09f * t + 0.12f * std::exp(-25.0f * t) + scars);
    }
    tube(m, path, radius, 12);
    return m;
}

// Where the fronds start: the top of the trunk.
const V3 kPalmCrown{1.6f, 9.0f, 0.1f * 0.14112f};

// The palm's crown: 14 fronds, each a drooping rachis with pairs of long narrow leaflets.
Mesh palmFronds(uint64_t seed) {
    Mesh m;
    Rng rng(seed ^ 0x9A1Aull);
    constexpr int kFronds = 14, kPairs = 28, kRachisSteps = 12;
    for (int f = 0; f < kFronds; ++f) {
        const float azimuth = 2.39996f * static_cast<float>(f) + rng.uniform(-0.15f, 0.15f);
        const float elevation = rng.uniform(-0.25f, 0.75f);
        const float len = rng.uniform(3.6f, 4.6f), droop = rng.uniform(1.4f, 2.6f) + elevation;
        const V3 out{std::cos(azimuth), 0, std::sin(azimuth)};
        const V3 d0 = normalize(out * std::cos(elevation) + V3{0, std::sin(elevation), 0});
        const auto at = [&](float s) {
            return kPalmCrown + d0 * (len * s) - V3{0, droop * s * s, 0};
        };
        std::vector<V3> path;
        std::vector<float> radius;
        for (int i = 0; i <= kRachisSteps; ++i) {
            const float s = static_cast<float>(i) / kRachisSteps;
            path.push_back(at(s));
            radius.push_back(0.045f * (1 - 0.8f * s));
        }
        tube(m, path, radius, 4);
        for (int i = 0; i < kPairs; ++i) {
            const float s = 0.08f + 0.9f * (static_cast<float>(i) + 0.5f) / kPairs;
            const V3 p = at(s);
            const V3 tangent = normalize(at(s + 0.01f) - p);
            const V3 across = normalize(cross(tangent, V3{0, 1, 0}));
            const float leaflet = 0.15f + 0.85f * std::pow(std::sin(kPi * s), 0.7f);
            for (float sign : {-1.0f, 1.0f}) {
                const V3 dir = across * sign + tangent * 0.45f + V3{0, -0.35f, 0};
                blade(
                    m, p, dir, tangent, leaflet, [](float t) { return 0.07f * (1 - 0.8f * t); },
                    -0.5f, 0.2f, 2);
            }
        }
    }
    return m;
}

// A shrub: a few woody stems and ~650 leaves scattered over a rounded crown.
Mesh bush(uint64_t seed) {
    Mesh m;
    Rng rng(seed ^ 0xB054ull);
    for (int s = 0; s < 7; ++s) {
        const float a = rng.uniform(0, 2 * kPi), lean = rng.uniform(0.2f, 0.6f);
        const V3 top{std::cos(a) * lean, rng.uniform(0.7f, 1.05f), std::sin(a) * lean};
        std::vector<V3> path;
        std::vector<float> radius;
        for (int i = 0; i <= 6; ++i) {
            const float t = static_cast<float>(i) / 6;
            path.push_back(V3{top.x * t * t, top.y * t, top.z * t * t});
            radius.push_back(0.03f * (1 - 0.7f * t));
        }
        tube(m, path, radius, 5);
    }
    for (int l = 0; l < 650; ++l) {
        // A point in the crown's outer shell (an ellipsoid 1.8 m wide, 1.2 m tall).
        const float a = rng.uniform(0, 2 * kPi), cz = rng.uniform(-0.3f, 1.0f);
        const float r = std::cbrt(rng.uniform(0.25f, 1.0f));
        const V3 dir{std::sqrt(1 - cz * cz) * std::cos(a), cz,
                     std::sqrt(1 - cz * cz) * std::sin(a)};
        const V3 p{dir.x * r * 0.9f, 0.6f + dir.y * r * 0.6f, dir.z * r * 0.9f};
        const V3 axis = normalize(perpendicular(dir) * rng.uniform(0.5f, 1.0f) + dir * 0.4f);
        const V3 side = rotate(cross(dir, axis), axis, rng.uniform(-0.6f, 0.6f));
        blade(
            m, p, axis, side, rng.uniform(0.14f, 0.22f),
            [](float t) { return 0.11f * std::sin(kPi * std::min(0.15f + t, 1.0f)); }, -0.4f, 0.15f,
            1);
    }
    return m;
}

// A fern: a dozen arching fronds, each a rachis with pairs of pinnae that shrink to the tip.
Mesh fern(uint64_t seed) {
    Mesh m;
    Rng rng(seed ^ 0xFE4Full);
    constexpr int kFronds = 12, kPairs = 18;
    for (int f = 0; f < kFronds; ++f) {
        const float azimuth = 2.39996f * static_cast<float>(f) + rng.uniform(-0.2f, 0.2f);
        const float elevation = rng.uniform(0.75f, 1.25f), len = rng.uniform(0.9f, 1.3f);
        const V3 out{std::cos(azimuth), 0, std::sin(azimuth)};
        const V3 d0 = out * std::cos(elevation) + V3{0, std::sin(elevation), 0};
        const float droop = rng.uniform(0.7f, 1.0f) * len;
        const auto at = [&](float s) { return d0 * (len * s) - V3{0, droop * s * s, 0}; };
        // The rachis as a thin ribbon, facing up.
        const V3 across = normalize(cross(d0, V3{0, 1, 0}));
        for (int i = 0; i < 10; ++i) {
            const float s0 = static_cast<float>(i) / 10, s1 = static_cast<float>(i + 1) / 10;
            const uint32_t a = m.add(at(s0) - across * 0.006f), b = m.add(at(s0) + across * 0.006f),
                           c = m.add(at(s1) + across * 0.004f), d = m.add(at(s1) - across * 0.004f);
            m.quad(a, b, c, d);
        }
        for (int i = 0; i < kPairs; ++i) {
            const float s = 0.15f + 0.83f * (static_cast<float>(i) + 0.5f) / kPairs;
            const V3 p = at(s);
            const V3 tangent = normalize(at(s + 0.01f) - p);
            const float pinna = 0.2f * std::sin(kPi * std::min(1.0f, 0.2f + s)) + 0.02f;
            for (float sign : {-1.0f, 1.0f})
                blade(
                    m, p, across * sign + tangent * 0.5f, tangent, pinna,
                    [](float t) { return 0.045f * (1 - 0.7f * t); }, -0.6f, 0.1f, 2);
        }
    }
    return m;
}

// An agave: a rosette of 28 thick, channelled, pointed leaves, upright inside, spreading out.
Mesh agave(uint64_t seed) {
    Mesh m;
    Rng rng(seed ^ 0xA6A7Eull);
    constexpr int kLeaves = 28, kSegments = 14;
    for (int l = 0; l < kLeaves; ++l) {
        const float order = static_cast<float>(l) / (kLeaves - 1); // 0 innermost
        const float azimuth = 2.39996f * static_cast<float>(l);
        const float elevation = (75.0f - 55.0f * order + rng.uniform(-5, 5)) * kPi / 180;
        const float len = 0.55f + 0.5f * order + rng.uniform(-0.05f, 0.05f);
        const V3 out{std::cos(azimuth), 0, std::sin(azimuth)};
        const V3 across = normalize(cross(out, V3{0, 1, 0}));
        V3 d = normalize(out * std::cos(elevation) + V3{0, std::sin(elevation), 0});
        V3 p = out * 0.04f;
        // Each ring: left edge, channel (top centre), right edge, keel (bottom centre).
        std::array<uint32_t, 4> prev{};
        for (int s = 0; s <= kSegments; ++s) {
            const float t = static_cast<float>(s) / kSegments;
            const float w =
                0.07f * (1 - t) * (0.6f + 0.4f * std::sin(kPi * std::min(1.0f, t + 0.5f)));
            const V3 normal = normalize(cross(across, d));
            const std::array<uint32_t, 4> ring{
                m.add(p - across * w), m.add(p - normal * (0.35f * w)), m.add(p + across * w),
                m.add(p - normal * (0.9f * w))};
            if (s > 0) {
                m.quad(prev[0], prev[1], ring[1], ring[0]); // upper face, left half
                m.quad(prev[1], prev[2], ring[2], ring[1]); // upper face, right half
                m.quad(prev[2], prev[3], ring[3], ring[2]); // lower face, right half
                m.quad(prev[3], prev[0], ring[0], ring[3]); // lower face, left half
            }
            prev = ring;
            p = p + d * (len / kSegments);
            // Outer leaves bend down towards their tips.
            d = normalize(rotate(d, across, -0.35f * order / kSegments));
        }
        const uint32_t tip = m.add(p);
        for (int k = 0; k < 4; ++k)
            m.triangle(prev[static_cast<size_t>(k)], prev[static_cast<size_t>((k + 1) % 4)], tip);
    }
    return m;
}

// A weathered rock: an icosphere subdivided three times, displaced by noise and flattened, with
// a flat bottom that sits in the sand.
Mesh rock(uint64_t seed) {
    Mesh m;
    const float g = (1 + std::sqrt(5.0f)) / 2;
    const V3 corners[12] = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                            {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                            {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    for (const V3& c : corners) m.add(normalize(c));
    m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                   {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                   {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                   {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    for (int level = 0; level < 3; ++level) {
        // Split every triangle in four, sharing each edge's midpoint between its two triangles.
        std::vector<std::array<uint32_t, 3>> next;
        std::vector<std::pair<uint64_t, uint32_t>> midpoints;
        const auto midpoint = [&](uint32_t a, uint32_t b) {
            const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
            for (const auto& [k, v] : midpoints)
                if (k == key) return v;
            const uint32_t v = m.add(normalize(m.points[a] + m.points[b]));
            midpoints.emplace_back(key, v);
            return v;
        };
        for (const auto& t : m.triangles) {
            const uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]),
                           ca = midpoint(t[2], t[0]);
            next.push_back({t[0], ab, ca});
            next.push_back({t[1], bc, ab});
            next.push_back({t[2], ca, bc});
            next.push_back({ab, bc, ca});
        }
        m.triangles = std::move(next);
    }
    const Noise noise(seed ^ 0x40CCull);
    for (V3& p : m.points) {
        const float r = 1 + 0.28f * noise.fbm(p * 1.7f, 4);
        p = V3{p.x * r * 0.6f, std::max(p.y * r * 0.4f, -0.08f) + 0.08f, p.z * r * 0.5f};
    }
    return m;
}

// ---------------------------------------------------------------------------------------------
// The island.

// A heightfield over [-kHalf, kHalf]^2: a low sandy island with dunes near the shore and a hill
// inland, sinking below the sea towards the edges.
class Island {
public:
    static constexpr float kHalf = 450.0f;   // the terrain is 900 m square
    static constexpr float kRadius = 270.0f; // nominal shoreline radius

    Island(uint64_t seed, int resolution) : noise_(seed ^ 0x151Aull), n_(resolution) {
        heights_.resize(static_cast<size_t>(n_) * static_cast<size_t>(n_));
        for (int j = 0; j < n_; ++j)
            for (int i = 0; i < n_; ++i) heights_[index(i, j)] = shape(coord(i), coord(j));
    }

    // The height of the triangulated surface (exactly what the mesh holds) at (x, z).
    float height(float x, float z) const {
        const float gx = std::clamp((x + kHalf) / cell(), 0.0f, static_cast<float>(n_ - 1) - 1e-3f);
        const float gz = std::clamp((z + kHalf) / cell(), 0.0f, static_cast<float>(n_ - 1) - 1e-3f);
        const int i = static_cast<int>(gx), j = static_cast<int>(gz);
        const float u = gx - static_cast<float>(i), v = gz - static_cast<float>(j);
        const float h00 = heights_[index(i, j)], h10 = heights_[index(i + 1, j)],
                    h01 = heights_[index(i, j + 1)], h11 = heights_[index(i + 1, j + 1)];
        // Cells are split along the (i, j)-(i+1, j+1) diagonal, as in mesh().
        return u >= v ? h00 + u * (h10 - h00) + v * (h11 - h10)
                      : h00 + v * (h01 - h00) + u * (h11 - h01);
    }

    // The surface normal of the smooth field at (x, z), for slopes.
    V3 normal(float x, float z) const {
        const float e = cell();
        const float dx = height(x + e, z) - height(x - e, z);
        const float dz = height(x, z + e) - height(x, z - e);
        return normalize(V3{-dx, 2 * e, -dz});
    }

    // 0 on the beach, 1 well inland: how far a point is from the shore, in shoreline radii.
    float inland(float x, float z) const { return 1 - warpedRadius(x, z); }

    Mesh mesh(std::vector<V3>& normals) const {
        Mesh m;
        m.points.reserve(heights_.size());
        normals.clear();
        normals.reserve(heights_.size());
        for (int j = 0; j < n_; ++j)
            for (int i = 0; i < n_; ++i) {
                m.add(V3{coord(i), heights_[index(i, j)], coord(j)});
                const auto h = [&](int a, int b) {
                    return heights_[index(std::clamp(a, 0, n_ - 1), std::clamp(b, 0, n_ - 1))];
                };
                normals.push_back(normalize(
                    V3{h(i - 1, j) - h(i + 1, j), 2 * cell(), h(i, j - 1) - h(i, j + 1)}));
            }
        for (int j = 0; j + 1 < n_; ++j)
            for (int i = 0; i + 1 < n_; ++i) {
                const auto v = [&](int a, int b) { return static_cast<uint32_t>(index(a, b)); };
                // Counter-clockwise seen from above, so the front faces +Y.
                m.triangle(v(i, j), v(i + 1, j + 1), v(i + 1, j));
                m.triangle(v(i, j), v(i, j + 1), v(i + 1, j + 1));
            }
        return m;
    }

private:
    float cell() const { return 2 * kHalf / static_cast<float>(n_ - 1); }
    float coord(int i) const { return -kHalf + cell() * static_cast<float>(i); }
    size_t index(int i, int j) const {
        return static_cast<size_t>(j) * static_cast<size_t>(n_) + static_cast<size_t>(i);
    }

    // Distance from the centre in shoreline radii, with the coast made irregular by noise.
    float warpedRadius(float x, float z) const {
        const float wx = 45 * noise_.fbm2(x / 160, z / 160, 3);
        const float wz = 45 * noise_.fbm2(x / 160 + 9.1f, z / 160 + 3.7f, 3);
        return std::sqrt((x + wx) * (x + wx) + (z + wz) * (z + wz)) / kRadius;
    }

    float shape(float x, float z) const {
        const float r = warpedRadius(x, z);
        // A gentle beach rising 6 m from the shore to the centre; steeper under water.
        float h = r <= 1 ? 6 * (1 - r) : -std::min(20 * (r - 1), 14.0f);
        // Dunes: ridges of |noise| across a band behind the beach, elongated along the wind.
        const float band = smoothstep(1.0f, 0.85f, r) * smoothstep(0.35f, 0.6f, r);
        const float ridge = 1 - std::abs(noise_.fbm2(x / 55 + 0.4f * z / 55, z / 22, 3));
        h += band * 4.5f * ridge * ridge;
        // The hill: a rough dome off centre, and a lower shoulder beside it.
        const auto dome = [&](float cx, float cz, float height, float sigma) {
            const float d2 = (x - cx) * (x - cx) + (z - cz) * (z - cz);
            return height * std::exp(-d2 / (2 * sigma * sigma));
        };
        const float rough = 0.75f + 0.5f * noise_.fbm2(x / 40, z / 40, 4);
        h += (dome(-70, -110, 55, 85) + dome(40, -150, 22, 70)) * rough;
        // Small bumps everywhere on land.
        h += smoothstep(1.05f, 0.9f, r) * 0.8f * noise_.fbm2(x / 12, z / 12, 3);
        // The terrain's edges are always under the sea.
        const float edge = std::max(std::abs(x), std::abs(z));
        return h - 25 * smoothstep(0.85f * kHalf, kHalf, edge);
    }

    Noise noise_;
    int n_;
    std::vector<float> heights_;
};

// ---------------------------------------------------------------------------------------------
// Placing things on the island.

// An instance: yaw and scale about the prototype's origin, then a move to the ground point.
struct Placement {
    V3 at;
    float yaw = 0, scale = 1;
};

// Where a kind of plant grows: height above the sea, how steep, how far inland, and a noise
// mask that clusters it.
struct Habitat {
    float minHeight, maxHeight;
    float minUp;                // smallest normal.y (flatness) accepted
    float minInland, maxInland; // see Island::inland
    float maskScale;            // wavelength of the clustering mask, metres
    float maskThreshold;        // mask noise above this grows the plant
    float minScale, maxScale;
    float sink;       // how far below the ground the base sits (slopes leave no gap)
    float minSpacing; // 0: none; otherwise a minimum distance between instances
};

std::vector<Placement> place(const Island& island, const Habitat& h, int count, uint64_t seed) {
    Rng rng(seed);
    const Noise mask(seed ^ 0x3A5Cull);
    std::vector<Placement> out;
    out.reserve(static_cast<size_t>(count));
    // Spacing is checked against a grid of cells one spacing wide (a point's neighbours are in
    // the 3 x 3 cells around it).
    const float cellSize = std::max(h.minSpacing, 1.0f);
    const int cells = static_cast<int>(std::ceil(2 * Island::kHalf / cellSize));
    std::vector<std::vector<V3>> grid(
        h.minSpacing > 0 ? static_cast<size_t>(cells) * static_cast<size_t>(cells) : 0);
    const auto cellOf = [&](float v) {
        return std::clamp(static_cast<int>((v + Island::kHalf) / cellSize), 0, cells - 1);
    };
    const long maxTries = 400L * count + 100000;
    for (long tries = 0; static_cast<int>(out.size()) < count && tries < maxTries; ++tries) {
        const float x = rng.uniform(-Island::kHalf, Island::kHalf);
        const float z = rng.uniform(-Island::kHalf, Island::kHalf);
        // Draws happen for every try, so a rejection never shifts later instances' numbers.
        const float yaw = rng.uniform(0, 2 * kPi), scale = rng.uniform(h.minScale, h.maxScale);
        const float y = island.height(x, z);
        if (y < h.minHeight || y > h.maxHeight) continue;
        const float in = island.inland(x, z);
        if (in < h.minInland || in > h.maxInland) continue;
        if (island.normal(x, z).y < h.minUp) continue;
        if (mask.fbm2(x / h.maskScale, z / h.maskScale, 3) < h.maskThreshold) continue;
        if (h.minSpacing > 0) {
            const int cx = cellOf(x), cz = cellOf(z);
            bool crowded = false;
            for (int a = std::max(cx - 1, 0); a <= std::min(cx + 1, cells - 1) && !crowded; ++a)
                for (int b = std::max(cz - 1, 0); b <= std::min(cz + 1, cells - 1) && !crowded; ++b)
                    for (const V3& q : grid[static_cast<size_t>(b) * cells + a])
                        if ((q.x - x) * (q.x - x) + (q.z - z) * (q.z - z) <
                            h.minSpacing * h.minSpacing)
                            crowded = true;
            if (crowded) continue;
            grid[static_cast<size_t>(cz) * cells + cx].push_back(V3{x, y, z});
        }
        out.push_back(Placement{V3{x, y - h.sink * scale, z}, yaw, scale});
    }
    return out;
}

// The instance file: per line the top three rows of the row-major matrix translate * rotateY *
// scale, which maps prototype space to the world.
std::string instanceText(const std::vector<Placement>& placements, const std::string& what) {
    std::string out = "umbra-instances 1\n# " + what + ": " + std::to_string(placements.size()) +
                      " instances, made by make_beach\n";
    char line[256];
    for (const Placement& p : placements) {
        const float c = std::cos(p.yaw) * p.scale, s = std::sin(p.yaw) * p.scale;
        std::snprintf(line, sizeof line, "%.6g 0 %.6g %.7g 0 %.6g 0 %.7g %.6g 0 %.6g %.7g\n", c, s,
                      p.at.x, p.scale, p.at.y, -s, c, p.at.z);
        out += line;
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Grass: one clump of blades as curves, instanced over the island.

struct Blade {
    std::vector<std::array<float, 4>> points; // x y z radius
};

// Blades rooted within 0.25 m of the clump's centre, 0.3-0.8 m long, leaning outwards and
// drooping towards their tips, their radius tapering from 6 mm to under 1 mm.
std::vector<Blade> grassClump(uint64_t seed, int blades) {
    Rng rng(seed ^ 0x6A55ull);
    std::vector<Blade> out;
    for (int b = 0; b < blades; ++b) {
        const float a = rng.uniform(0, 2 * kPi), r = 0.25f * std::sqrt(rng.uniform());
        const V3 root{r * std::cos(a), 0, r * std::sin(a)};
        // Outward from the centre, with some randomness.
        const float lean = a + rng.uniform(-0.6f, 0.6f);
        const V3 outward{std::cos(lean), 0, std::sin(lean)};
        const float tilt = rng.uniform(0.1f, 0.6f) + 0.8f * r; // radians from vertical
        const float len = rng.uniform(0.3f, 0.8f), droop = rng.uniform(0.2f, 0.9f);
        Blade blade;
        V3 p = root;
        float angle = tilt;
        constexpr int kPoints = 5;
        for (int i = 0; i < kPoints; ++i) {
            const float t = static_cast<float>(i) / (kPoints - 1);
            blade.points.push_back({p.x, p.y, p.z, 0.006f * (1 - 0.9f * t)});
            // The blade bends further from vertical along its length.
            angle += droop / (kPoints - 1);
            const V3 dir = outward * std::sin(angle) + V3{0, std::cos(angle), 0};
            p = p + dir * (len / (kPoints - 1));
        }
        out.push_back(std::move(blade));
    }
    return out;
}

std::string curvesText(const std::vector<Blade>& blades) {
    std::string out = "umbra-curves 1\n# one grass clump: " + std::to_string(blades.size()) +
                      " blades, x y z radius per point, made by make_beach\n";
    char num[64];
    for (const Blade& b : blades) {
        for (size_t i = 0; i < b.points.size(); ++i) {
            const auto& q = b.points[i];
            std::snprintf(num, sizeof num, "%s%.6g %.6g %.6g %.6g", i ? " " : "", q[0], q[1], q[2],
                          q[3]);
            out += num;
        }
        out += "\n";
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Options.

struct Options {
    fs::path out;
    uint64_t seed = 1;
    std::optional<fs::path> cloud;
    bool small = false;
};

void printUsage(std::FILE* to) {
    std::fprintf(to, "usage: make_beach --out DIR [--seed N] [--cloud FILE.vdb] [--small]\n"
                     "  --out DIR     where the scene and its assets are written (created if "
                     "missing)\n"
                     "  --cloud FILE  the cloud VDB (make_cloud); default DIR/cloud.vdb\n"
                     "  --small       a tiny version for quick checks (hundreds of instances, "
                     "320x180)\n");
}

std::optional<int> parseArgs(int argc, char** argv, Options& opts) {
    const auto fail = [](const std::string& msg) {
        std::fprintf(stderr, "make_beach: %s\n", msg.c_str());
        printUsage(stderr);
        return std::optional<int>(kExitBadArgs);
    };
    for (int i = 1; i < argc; ++i) {
        const std::string_view arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            printUsage(stdout);
            return 0;
        }
        if (arg == "--small") {
            opts.small = true;
            continue;
        }
        if (arg != "--out" && arg != "--seed" && arg != "--cloud")
            return fail("unknown argument '" + std::string(arg) + "'");
        // A value that looks like an option means the real value was left out.
        if (i + 1 >= argc || std::string_view(argv[i + 1]).rfind("--", 0) == 0)
            return fail(std::string(arg) + " needs a value");
        const std::string_view value = argv[++i];
        if (value.empty()) return fail(std::string(arg) + " needs a non-empty value");
        if (arg == "--out") {
            opts.out = std::string(value);
        } else if (arg == "--cloud") {
            opts.cloud = fs::path(std::string(value));
        } else {
            const auto [end, err] =
                std::from_chars(value.data(), value.data() + value.size(), opts.seed);
            if (err != std::errc() || end != value.data() + value.size())
                return fail("--seed must be a non-negative integer, got '" + std::string(value) +
                            "'");
        }
    }
    if (opts.out.empty()) return fail("--out is required");
    return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// The scene file.

// A prototype mesh, the object that instances it, and its material.
struct Part {
    const char* mesh;
    const char* object;
    const char* material;
    Mesh geometry;
};

// A kind of plant: its parts share one instance list (NAME.instances).
struct Plant {
    const char* name;
    Habitat habitat;
    int count; // instances in the full scene
    std::vector<Part> parts;
};

// An instanced mesh object of the scene file.
struct Written {
    std::string object, mesh, material, instances;
};

// The direction the sunlight travels: from behind the clouds (low in the west-north-west of
// the picture) towards the camera, 34 degrees above the horizon.
constexpr V3 kSun{0.45f, -0.5f, 0.55f};

std::string sceneJson(const Options& opts, const std::string& cloudPath,
                      const std::vector<Written>& plants) {
    const int width = opts.small ? 320 : 1920, height = opts.small ? 180 : 1080;
    const int spp = opts.small ? 16 : 64;
    std::string j;
    j += "{\n";
    j += "  \"render\": {\"resolution\": [" + std::to_string(width) + ", " +
         std::to_string(height) + "], \"spp\": " + std::to_string(spp) +
         ", \"max_depth\": 8, \"seed\": " + std::to_string(opts.seed) + "},\n";
    // A drone's view from 45 m over the sea, across the beach to the hill and the clouds.
    j += R"(  "camera": {"eye": [-10, 45, 390], "target": [-40, 20, -150], "fov": 52},
  "materials": {
    "sand": {"type": "diffuse", "albedo": [0.78, 0.69, 0.52]},
    "sea": {"type": "principled", "base_color": [0.01, 0.06, 0.08], "roughness": 0.12},
    "bark": {"type": "diffuse", "albedo": [0.36, 0.28, 0.2]},
    "palm_leaf": {"type": "diffuse", "albedo": [0.22, 0.36, 0.09]},
    "bush_leaf": {"type": "diffuse", "albedo": [0.12, 0.27, 0.07]},
    "fern_leaf": {"type": "diffuse", "albedo": [0.16, 0.4, 0.1]},
    "agave_leaf": {"type": "diffuse", "albedo": [0.32, 0.46, 0.38]},
    "rock": {"type": "diffuse", "albedo": [0.42, 0.4, 0.37]},
    "grass": {"type": "diffuse", "albedo": [0.36, 0.44, 0.15]}
  },
  "objects": [
    {"name": "terrain", "shape": {"type": "mesh", "file": "terrain.ply"}, "material": "sand"},
    {"name": "sea", "shape": {"type": "quad"}, "material": "sea",
     "transform": [{"scale": 4000}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
)";
    for (const Written& w : plants)
        j += "    {\"name\": \"" + w.object + "\", \"shape\": {\"type\": \"mesh\", \"file\": \"" +
             w.mesh + "\"}, \"material\": \"" + w.material +
             "\",\n     \"instances\": {\"file\": \"" + w.instances + "\"}},\n";
    j +=
        R"(    {"name": "grass", "shape": {"type": "curves", "file": "grass.curves", "style": "flat"},
     "material": "grass", "instances": {"file": "grass.instances"}},
)";
    // Three placements of the one cloud grid (make_cloud's index space: the base centred on the
    // origin, about 1000 x 680 x 1225 units), 200-260 m wide, their bases 130-160 m up. Each is
    // put where the sun lays its shadow's middle on a chosen point of the island; the sun shines
    // from behind them, so they stand in the sky beyond the island and their shadows reach
    // towards the camera.
    struct CloudPlace {
        const char* name;
        float scale, yaw, base, shadowX, shadowZ;
    };
    const CloudPlace clouds[] = {{"cloud_a", 0.26f, 20, 160, -80, -60},
                                 {"cloud_b", 0.22f, 115, 140, 140, 60},
                                 {"cloud_c", 0.2f, -40, 130, -150, 160}};
    char buf[512];
    for (const CloudPlace& c : clouds) {
        // The grid's middle is about 330 units above its base.
        const float middle = c.base + 330 * c.scale;
        const float x = c.shadowX + kSun.x / kSun.y * middle;
        const float z = c.shadowZ + kSun.z / kSun.y * middle;
        std::snprintf(buf, sizeof buf,
                      "    {\"name\": \"%s\", \"medium\": {\"type\": \"vdb\", \"file\": \"%s\", "
                      "\"density_scale\": 0.25,\n"
                      "                                 \"albedo\": 0.99, \"g\": 0.5},\n"
                      "     \"transform\": [{\"scale\": %g}, {\"rotate\": {\"axis\": [0, 1, 0], "
                      "\"angle\": %g}}, {\"translate\": [%.1f, %g, %.1f]}]}%s\n",
                      c.name, cloudPath.c_str(), c.scale, c.yaw, x, c.base, z,
                      &c == &clouds[2] ? "" : ",");
        j += buf;
    }
    std::snprintf(buf, sizeof buf,
                  "  ],\n"
                  "  \"lights\": [\n"
                  "    {\"name\": \"sun\", \"type\": \"directional\", \"direction\": [%g, %g, %g], "
                  "\"irradiance\": 3.5,\n"
                  "     \"angle\": 0.53},\n",
                  kSun.x, kSun.y, kSun.z);
    j += buf;
    j += R"(    {"name": "sky", "type": "environment", "radiance": [0.16, 0.26, 0.52]}
  ],
  "shadow_layers": {"casters": ["cloud_a", "cloud_b", "cloud_c"]}
}
)";
    return j;
}

// A path as the scene file should name it: relative to the scene's folder when it can be.
std::string pathFromScene(const fs::path& file, const fs::path& sceneDir) {
    const fs::path rel = fs::absolute(file).lexically_normal().lexically_proximate(
        fs::absolute(sceneDir).lexically_normal());
    return rel.generic_string();
}

std::string megabytes(size_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f MB", static_cast<double>(bytes) / 1e6);
    return buf;
}

} // namespace

int main(int argc, char** argv) {
    Options opts;
    if (const auto code = parseArgs(argc, argv, opts)) return *code;
    std::error_code ec;
    fs::create_directories(opts.out, ec);
    if (ec || !fs::is_directory(opts.out)) {
        std::fprintf(stderr, "make_beach: cannot create %s: %s\n", opts.out.c_str(),
                     ec ? ec.message().c_str() : "not a directory");
        return kExitFailure;
    }
    const fs::path cloud = opts.cloud ? *opts.cloud : opts.out / "cloud.vdb";
    // The full scene's counts; --small divides them.
    const int divide = opts.small ? 50 : 1;
    Rng seeds(opts.seed);
    size_t bytesWritten = 0;
    const auto write = [&](const std::string& name, const std::string& bytes) {
        if (!writeFile(opts.out / name, bytes)) return false;
        bytesWritten += bytes.size();
        return true;
    };

    // The terrain.
    const Island island(seeds.next(), opts.small ? 256 : 512);
    {
        std::vector<V3> normals;
        const Mesh terrain = island.mesh(normals);
        if (!write("terrain.ply", plyBytes(terrain, normals))) return kExitFailure;
        std::printf("make_beach: terrain.ply: %zu vertices, %zu triangles\n", terrain.points.size(),
                    terrain.triangles.size());
    }

    // The plants: a prototype mesh each (the palm in two, trunk and crown, sharing one instance
    // list) and where they grow.
    const uint64_t plantSeed = seeds.next();
    std::vector<Plant> plants;
    //                        height   up     inland         mask          scale        sink spacing
    plants.push_back(
        {"palm", {0.6f, 9, 0.9f, 0.02f, 0.42f, 90, -0.25f, 0.75f, 1.25f, 0.3f, 5}, 800, {}});
    plants.back().parts.push_back({"palm_trunk.ply", "palm_trunks", "bark", palmTrunk()});
    plants.back().parts.push_back(
        {"palm_fronds.ply", "palm_fronds", "palm_leaf", palmFronds(plantSeed)});
    plants.push_back(
        {"bush", {2, 60, 0.75f, 0.15f, 1.0f, 45, -0.2f, 0.6f, 1.5f, 0.1f, 0}, 6000, {}});
    plants.back().parts.push_back({"bush.ply", "bushes", "bush_leaf", bush(plantSeed)});
    plants.push_back(
        {"fern", {2.5f, 60, 0.8f, 0.3f, 1.0f, 30, -0.1f, 0.7f, 1.4f, 0.05f, 0}, 7000, {}});
    plants.back().parts.push_back({"fern.ply", "ferns", "fern_leaf", fern(plantSeed)});
    plants.push_back(
        {"agave", {1.2f, 14, 0.85f, 0.05f, 0.55f, 60, -0.15f, 0.6f, 1.3f, 0.05f, 0}, 3500, {}});
    plants.back().parts.push_back({"agave.ply", "agaves", "agave_leaf", agave(plantSeed)});
    plants.push_back(
        {"rock", {0.2f, 70, 0.5f, -0.05f, 1.0f, 70, -0.3f, 0.4f, 2.2f, 0.15f, 0}, 3500, {}});
    plants.back().parts.push_back({"rock.ply", "rocks", "rock", rock(plantSeed)});

    std::vector<Written> written;
    size_t instances = 0, instanceEntries = 0, instancedTriangles = 0;
    for (size_t k = 0; k < plants.size(); ++k) {
        const Plant& plant = plants[k];
        const int count = std::max(1, plant.count / divide);
        // Each kind draws from its own stream: changing one kind's count moves no other.
        const std::vector<Placement> where =
            place(island, plant.habitat, count, mix64(plantSeed + 0x51ED + k));
        const std::string list = std::string(plant.name) + ".instances";
        if (!write(list, instanceText(where, plant.name))) return kExitFailure;
        size_t triangles = 0;
        for (const Part& part : plant.parts) {
            if (!write(part.mesh, plyBytes(part.geometry, part.geometry.normals())))
                return kExitFailure;
            triangles += part.geometry.triangles.size();
            written.push_back({part.object, part.mesh, part.material, list});
            instanceEntries += where.size();
        }
        instances += where.size();
        instancedTriangles += triangles * where.size();
        std::printf("make_beach: %-8s %6zu instances (%d asked) x %5zu triangles = %6.2f M\n",
                    plant.name, where.size(), count, triangles,
                    static_cast<double>(triangles * where.size()) / 1e6);
    }

    // Grass.
    const int bladesPerClump = 96;
    const int clumps = opts.small ? 40 : 11000;
    const std::vector<Blade> clump = grassClump(seeds.next(), bladesPerClump);
    if (!write("grass.curves", curvesText(clump))) return kExitFailure;
    const Habitat grassland{1.0f, 45, 0.8f, 0.08f, 1.0f, 35, -0.35f, 0.7f, 1.3f, 0.02f, 0};
    const std::vector<Placement> tufts =
        place(island, grassland, clumps, mix64(plantSeed ^ 0x6A55ull));
    if (!write("grass.instances", instanceText(tufts, "grass"))) return kExitFailure;

    const std::string cloudPath = pathFromScene(cloud, opts.out);
    if (!write("scene.json", sceneJson(opts, cloudPath, written))) return kExitFailure;

    std::printf("make_beach: %zu plant instances (%zu instance entries with the palms' two "
                "parts), %.1f M instanced triangles\n",
                instances, instanceEntries, static_cast<double>(instancedTriangles) / 1e6);
    std::printf("make_beach: grass: %zu clumps x %d blades = %zu curves (%zu points each)\n",
                tufts.size(), bladesPerClump, tufts.size() * bladesPerClump,
                clump.front().points.size());
    std::printf("make_beach: wrote %s/scene.json and its assets (%s)\n", opts.out.c_str(),
                megabytes(bytesWritten).c_str());
    if (!fs::exists(cloud))
        std::printf("make_beach: note: %s does not exist yet; make it with make_cloud --out %s\n",
                    cloud.c_str(), cloud.c_str());
    return 0;
}
