#include "core/media/tracking.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace umbra {
namespace {

struct TaggedSegment {
    float t0, t1, sigma_major;
    int medium;
};

// Reused per thread: tracking runs millions of times and must not allocate.
thread_local std::vector<MajorantSegment> tl_segments;
thread_local std::vector<TaggedSegment> tl_tagged;
thread_local std::vector<float> tl_breaks;

// -log(1 - u) / sigma, with 1 - u in (0, 1]: logf costs much less than log1pf, and the
// precision log1p buys for tiny u does not matter for a free-flight distance.
float exp_sample(Pcg32& rng, float sigma) {
    return -std::log(1.0f - rng.uniform()) / sigma;
}

// Free-flight sampling across piecewise-constant majorant segments. The sampled optical depth
// left over at a segment's end carries into the next (the exponential is memoryless), so one
// logarithm is drawn per tentative collision rather than one per segment — a ray crossing a
// VDB's majorant grid passes dozens of cells between collisions.
struct FreeFlight {
    float tau;
    explicit FreeFlight(Pcg32& rng) : tau(exp_sample(rng, 1.0f)) {}
    // Tentative collisions in [t0, t1) under majorant `m`: `hit(t)` for each, until it returns
    // false (then walk returns false too).
    template <class Hit> bool walk(float t0, float t1, float m, Pcg32& rng, Hit&& hit) {
        float t = t0;
        for (;;) {
            const float span = (t1 - t) * m;
            if (tau >= span) {
                tau -= span;
                return true;
            }
            t += tau / m;
            tau = exp_sample(rng, 1.0f);
            if (!hit(t)) return false;
        }
    }
};

// The majorant segments of every medium in `active` along (tmin, tmax), tagged with their
// medium, and the sorted distinct distances where any of them starts or ends. False if none.
// `local[i]` is the ray in medium i's frame (MediumSet::local_ray).
bool collect_tagged(const std::vector<const Medium*>& media, const Ray* local, float tmin,
                    float tmax, uint64_t active, std::vector<TaggedSegment>& tagged,
                    std::vector<float>& breaks) {
    tagged.clear();
    for (size_t i = 0; i < media.size(); ++i) {
        if (!(active >> i & 1)) continue;
        auto& segs = tl_segments;
        segs.clear();
        media[i]->majorants(local[i], tmin, tmax, segs);
        for (const auto& s : segs) tagged.push_back({s.t0, s.t1, s.sigma_major, int(i)});
    }
    if (tagged.empty()) return false;
    breaks.clear();
    for (const auto& s : tagged) breaks.push_back(s.t0), breaks.push_back(s.t1);
    std::sort(breaks.begin(), breaks.end());
    breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
    return true;
}

thread_local Ray tl_local[64];

} // namespace

MediumSet::MediumSet(std::vector<const Medium*> media, std::vector<Motion> motion)
    : media_(std::move(media)), motion_(std::move(motion)) {
    if (media_.size() > 64) throw std::invalid_argument("at most 64 media are supported");
    motion_.resize(media_.size());
    for (size_t i = 0; i < media_.size(); ++i) {
        const Medium* m = media_[i];
        Bounds3 b = m->world_bounds();
        if (motion_[i].moves()) {
            // Each corner at any time is a convex combination of its images at the steps.
            moving_ |= uint64_t(1) << i;
            Bounds3 all;
            for (const Mat4& s : motion_[i].steps)
                for (int c = 0; c < 8; ++c)
                    all.extend(
                        Motion::point(s, Vec3(c & 1 ? b.hi.x : b.lo.x, c & 2 ? b.hi.y : b.lo.y,
                                              c & 4 ? b.hi.z : b.lo.z)));
            b = all;
        }
        bounds_.push_back(b);
        chromatic_ = chromatic_ || m->chromatic();
        emissive_ = emissive_ || m->emissive;
    }
}

Ray MediumSet::local_ray(int m, const Ray& ray) const {
    if (!(moving_ >> m & 1)) return ray;
    const Mat4 inv = Motion::inverse(motion_[size_t(m)].at(ray.time));
    return {Motion::point(inv, ray.o), Motion::vector(inv, ray.d), ray.time};
}

Rgb MediumSet::albedo_at(int m, const Ray& ray, float t) const {
    return media_[size_t(m)]->albedo_at(local_ray(m, ray).at(t), ray.time);
}

namespace {
// The ray in every active medium's frame, in a per-thread array indexed by medium.
const Ray* local_rays(const MediumSet& set, const Ray& ray, uint64_t active) {
    for (uint64_t a = active; a; a &= a - 1) {
        const int m = __builtin_ctzll(a);
        tl_local[m] = set.local_ray(m, ray);
    }
    return tl_local;
}
} // namespace

uint64_t MediumSet::overlapping(const Ray& ray, float tmax) const {
    uint64_t mask = 0;
    for (size_t i = 0; i < media_.size(); ++i) {
        float t0 = 0, t1 = tmax;
        if (bounds_[i].intersect(ray, t0, t1)) mask |= uint64_t(1) << i;
    }
    return mask;
}

MediumEvent MediumSet::delta_track(const Ray& ray, float tmin, float tmax, uint64_t ignore,
                                   Pcg32& rng, TrackingStats& stats, SpectralTrack* spectral,
                                   EmissionGather* emission) const {
    MediumEvent ev;
    const uint64_t active = overlapping(ray, tmax) & ~ignore;
    if (!active) return ev;
    if ((spectral && chromatic_) || (emission && emissive_))
        return track_general(ray, tmin, tmax, active, rng, stats, spectral, emission);
    if ((active & (active - 1)) == 0) {
        // One medium: track lazily along its majorants, stopping at the first real collision.
        const int m = __builtin_ctzll(active);
        const Medium& med = *media_[m];
        const Ray local = local_ray(m, ray);
        FreeFlight flight(rng);
        MajorantLambda track([&](const MajorantSegment& s) {
            return flight.walk(s.t0, s.t1, s.sigma_major, rng, [&](float t) {
                ++stats.density_lookups;
                if (rng.uniform() * s.sigma_major < med.sigma_t(local.at(t), ray.time)) {
                    ev.collided = true;
                    ev.t = t;
                    ev.medium = m;
                    return false;
                }
                return true;
            });
        });
        med.march(local, tmin, tmax, track);
        return ev;
    }
    // Several media: split the ray at every segment end; within each piece the combined
    // majorant is the sum of the segments covering it.
    auto& tagged = tl_tagged;
    auto& breaks = tl_breaks;
    const Ray* local = local_rays(*this, ray, active);
    if (!collect_tagged(media_, local, tmin, tmax, active, tagged, breaks)) return ev;
    FreeFlight flight(rng);
    for (size_t b = 0; b + 1 < breaks.size(); ++b) {
        const float a = breaks[b], e = breaks[b + 1];
        const float mid = 0.5f * (a + e);
        float major = 0;
        for (const auto& s : tagged)
            if (s.t0 <= mid && mid < s.t1) major += s.sigma_major;
        if (major <= 0) continue;
        const bool more = flight.walk(a, e, major, rng, [&](float t) {
            float u = rng.uniform() * major;
            for (const auto& s : tagged) {
                if (!(s.t0 <= mid && mid < s.t1)) continue;
                ++stats.density_lookups;
                const float st = media_[s.medium]->sigma_t(local[s.medium].at(t), ray.time);
                if (u < st) {
                    ev.collided = true;
                    ev.t = t;
                    ev.medium = s.medium;
                    return false;
                }
                u -= st;
            }
            return true;
        });
        if (!more) return ev;
    }
    return ev;
}

MediumEvent MediumSet::track_general(const Ray& ray, float tmin, float tmax, uint64_t active,
                                     Pcg32& rng, TrackingStats& stats, SpectralTrack* spectral,
                                     EmissionGather* emission) const {
    MediumEvent ev;
    auto& tagged = tl_tagged;
    auto& breaks = tl_breaks;
    const Ray* local = local_rays(*this, ray, active);
    if (!collect_tagged(media_, local, tmin, tmax, active, tagged, breaks)) return ev;

    // Free flights sample the hero channel's combined majorant; every other channel's
    // measurement and pdf change by the same factor (tracking.h), accumulated in `factor`.
    const int h = spectral ? spectral->hero : 0;
    const Rgb r_path = spectral ? spectral->r_path : Rgb(1.0f);
    Rgb factor(1.0f);
    auto flight_factor = [&](const Rgb& major, float dist) {
        const Rgb d = major - Rgb(major[h]);
        if (d.x != 0 || d.y != 0 || d.z != 0)
            factor *= Rgb(std::exp(-d.x * dist), std::exp(-d.y * dist), std::exp(-d.z * dist));
    };
    FreeFlight flight(rng);
    for (size_t b = 0; b + 1 < breaks.size(); ++b) {
        const float a = breaks[b], e = breaks[b + 1];
        const float mid = 0.5f * (a + e);
        Rgb major(0.0f);
        for (const auto& s : tagged)
            if (s.t0 <= mid && mid < s.t1) major += media_[s.medium]->chroma * s.sigma_major;
        if (is_black(major)) continue;
        float t_prev = a;
        const bool more = major[h] <= 0 || flight.walk(a, e, major[h], rng, [&](float t) {
            flight_factor(major, t - t_prev);
            t_prev = t;
            if (emission) {
                // The tentative collision, of density major[c] under hero c, also samples the
                // emission at p.
                const float m = mean(r_path * factor * major) / major[h];
                for (const auto& s : tagged) {
                    const Medium& med = *media_[s.medium];
                    if (!med.emissive || !(s.t0 <= mid && mid < s.t1)) continue;
                    const Rgb le = med.emission_at(local[s.medium].at(t), ray.time);
                    if (!is_black(le) && m > 0)
                        emission->add(s.medium, factor * le / (major[h] * m));
                }
            }
            float u = rng.uniform() * major[h];
            Rgb null = major;
            for (const auto& s : tagged) {
                if (!(s.t0 <= mid && mid < s.t1)) continue;
                ++stats.density_lookups;
                const Medium& med = *media_[s.medium];
                const Rgb st = med.chroma * med.sigma_t(local[s.medium].at(t), ray.time);
                if (u < st[h]) {
                    ev.collided = true;
                    ev.t = t;
                    ev.medium = s.medium;
                    factor *= med.chroma / med.chroma[h];
                    return false;
                }
                u -= st[h];
                null -= st;
            }
            if (null[h] > 0) factor *= max(null, Rgb(0.0f)) / null[h];
            return true;
        });
        if (!more) break;
        flight_factor(major, e - t_prev);
    }
    if (spectral) spectral->factor = factor;
    return ev;
}

Rgb MediumSet::transmittance(int m, const Ray& world_ray, float tmax, Pcg32& rng,
                             TrackingStats& stats) const {
    float t0 = 0, t1 = tmax;
    if (!bounds_[m].intersect(world_ray, t0, t1)) return Rgb(1.0f);
    const Medium& med = *media_[m];
    const Ray ray = local_ray(m, world_ray);
    if (med.homogeneous()) {
        double tau = 0;
        MajorantLambda sum([&](const MajorantSegment& s) {
            tau += double(s.t1 - s.t0) * s.sigma_major;
            return true;
        });
        med.march(ray, 0.0f, tmax, sum);
        if (!med.chromatic()) return Rgb(float(std::exp(-tau)));
        const Rgb& c = med.chroma;
        return {float(std::exp(-tau * c.x)), float(std::exp(-tau * c.y)),
                float(std::exp(-tau * c.z))};
    }
    // Ratio tracking against the largest channel's majorant: each channel's factor
    // 1 - sigma_t,c / majorant stays in [0, 1].
    Rgb tr(1.0f);
    FreeFlight flight(rng);
    MajorantLambda ratio([&](const MajorantSegment& s) {
        return flight.walk(s.t0, s.t1, s.sigma_major, rng, [&](float t) {
            ++stats.density_lookups;
            tr *= Rgb(1.0f) - med.chroma * (med.sigma_t(ray.at(t), ray.time) / s.sigma_major);
            // Russian roulette on faint estimates keeps the cost bounded; unbiased.
            if (max_component(tr) < 0.1f) {
                if (rng.uniform() < 0.5f) {
                    tr = Rgb(0.0f);
                    return false;
                }
                tr *= 2;
            }
            return true;
        });
    });
    med.march(ray, 0.0f, tmax, ratio);
    return max(tr, Rgb(0.0f));
}

} // namespace umbra
