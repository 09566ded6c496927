#include "core/media/homogeneous_medium.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <tuple>
#include <unordered_map>
#include <vector>

namespace umbra {

HomogeneousBoxMedium::HomogeneousBoxMedium(float sigma_t, const Transform& object_to_world)
    : sigma_t_(sigma_t), world_to_object_(object_to_world.inverse()) {
    for (int i = 0; i < 8; ++i)
        bounds_.extend(object_to_world.point(
            Vec3(i & 1 ? 1.f : -1.f, i & 2 ? 1.f : -1.f, i & 4 ? 1.f : -1.f)));
}

void HomogeneousBoxMedium::march(const Ray& ray, float tmin, float tmax,
                                 MajorantVisitor& visitor) const {
    // The object-space ray keeps the world-space parameter t (its direction is not renormalised).
    const Ray local{world_to_object_.point(ray.o), world_to_object_.vector(ray.d)};
    Bounds3 unit;
    unit.lo = Vec3(-1.0f);
    unit.hi = Vec3(1.0f);
    float t0 = tmin, t1 = tmax;
    if (unit.intersect(local, t0, t1) && t1 > t0 && sigma_t_ > 0)
        visitor.visit({t0, t1, sigma_t_, sigma_t_});
}

namespace {
uint64_t next_id() {
    static std::atomic<uint64_t> n{1};
    return n++;
}
} // namespace

HomogeneousMeshMedium::HomogeneousMeshMedium(float sigma_t, TriangleMesh mesh)
    : sigma_t_(sigma_t), id_(next_id()), mesh_(std::make_unique<TriangleMesh>(std::move(mesh))),
      accel_(std::make_unique<Accel>(true)) {
    accel_->add_mesh(*mesh_, 0);
    accel_->commit();
    for (const Vec3& p : mesh_->positions) bounds_.extend(p);
}

void HomogeneousMeshMedium::march(const Ray& ray, float tmin, float tmax,
                                  MajorantVisitor& visitor) const {
    if (sigma_t_ <= 0) return;
    // Crossings are enumerated only within the mesh's bounds, so a wrong parity can never
    // extend an "inside" span beyond them.
    float b0 = tmin, b1 = kInfinity;
    if (!bounds_.intersect(ray, b0, b1)) return;
    b1 = std::nextafter(b1, kInfinity); // a crossing on the bounds themselves is kept
    // The crossings of the last ray marched, per thread: the medium set's merge marches a ray
    // again from where it stopped (tracking.cpp), and that must not enumerate them again.
    struct Cache {
        uint64_t owner = 0;
        Vec3 o, d;
        float from = 0;
        std::vector<float> crossings; // deduplicated, increasing, all > from
    };
    thread_local Cache cache;
    thread_local std::vector<Crossing> hits;
    thread_local std::vector<float> crossings;
    auto same = [](const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; };
    if (!(cache.owner == id_ && same(cache.o, ray.o) && same(cache.d, ray.d) &&
          tmin >= cache.from)) {
        accel_->all_crossings(ray, tmin, b1, hits);
        // All crossings from tmin on: their parity tells whether the ray starts inside. Hits of
        // the same facing at (nearly) the same t are one crossing (a ray through an edge shared
        // by two triangles); hits of opposite facing are two (a ray grazing a silhouette edge
        // goes in and out), so merging them would flip the parity.
        cache.crossings.clear();
        for (size_t i = 0; i < hits.size(); ++i) {
            bool duplicate = false;
            for (size_t j = i;
                 j-- > 0 && hits[i].t - hits[j].t <= 1e-6f * (1 + std::fabs(hits[i].t));)
                if (hits[j].front == hits[i].front) duplicate = true;
            if (!duplicate) cache.crossings.push_back(hits[i].t);
        }
        cache.owner = id_, cache.o = ray.o, cache.d = ray.d, cache.from = tmin;
    }
    // Those after tmin (a march resumed at a crossing starts just past it).
    crossings.clear();
    for (float t : cache.crossings)
        if (t > tmin || (t == tmin && tmin == cache.from)) crossings.push_back(t);
    const int n = int(crossings.size());
    bool inside = (n % 2) == 1;
    float start = tmin;
    const float end_all = std::min(tmax, b1);
    for (int i = 0; i <= n; ++i) {
        const float end = i < n ? crossings[i] : end_all;
        if (inside) {
            const float a = std::max(start, tmin), b = std::min(end, end_all);
            if (b > a && !visitor.visit({a, b, sigma_t_, sigma_t_})) return;
        }
        if (end >= end_all) break;
        inside = !inside;
        start = end;
    }
}

size_t count_open_edges(const TriangleMesh& mesh) {
    std::map<std::tuple<float, float, float>, uint32_t> weld;
    std::vector<uint32_t> remap(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const Vec3& p = mesh.positions[i];
        remap[i] = weld.emplace(std::make_tuple(p.x, p.y, p.z), static_cast<uint32_t>(weld.size()))
                       .first->second;
    }
    std::unordered_map<uint64_t, int> edges;
    for (size_t t = 0; t < mesh.triangle_count(); ++t)
        for (int e = 0; e < 3; ++e) {
            uint32_t a = remap[mesh.indices[3 * t + e]],
                     b = remap[mesh.indices[3 * t + (e + 1) % 3]];
            if (a > b) std::swap(a, b);
            ++edges[(static_cast<uint64_t>(a) << 32) | b];
        }
    size_t open = 0;
    for (const auto& [key, count] : edges)
        if (count != 2) ++open;
    return open;
}

} // namespace umbra
