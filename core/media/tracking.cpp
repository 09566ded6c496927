#include "core/media/tracking.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace umbra {
namespace {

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

// One medium's majorant segments, pulled a chunk at a time: each refill marches again from
// where the last chunk ended and stops after a chunk, so a ray that collides early never walks
// the rest of a large medium, and nothing is sorted.
struct SegmentCursor {
    static constexpr int kChunk = 16;
    const Medium* medium = nullptr;
    const Ray* ray = nullptr;
    float tmax = 0, resume = 0;
    MajorantSegment buf[kChunk];
    int n = 0, i = 0;
    bool exhausted = false; // the march has nothing after buf
    void start(const Medium* m, const Ray* r, float t0, float t1) {
        medium = m, ray = r, resume = t0, tmax = t1, n = i = 0, exhausted = false;
    }
    // The first segment that ends after t, or null when there is none.
    const MajorantSegment* at(float t) {
        for (;;) {
            while (i < n && buf[i].t1 <= t) ++i;
            if (i < n) return &buf[i];
            if (exhausted) return nullptr;
            refill();
        }
    }
    void refill() {
        n = i = 0;
        MajorantLambda take([&](const MajorantSegment& s) {
            if (s.t1 <= s.t0) return true;
            buf[n++] = s;
            return n < kChunk;
        });
        medium->march(*ray, resume, tmax, take);
        if (n < kChunk) exhausted = true;
        if (n > 0) resume = buf[n - 1].t1;
    }
};

// The k-way merge of the active media's marches: consecutive pieces of the ray, each with the
// media whose segments cover it and their majorants.
class MergedMarch {
public:
    void start(const std::vector<const Medium*>& media, const Ray* local, float tmin, float tmax,
               uint64_t active) {
        t_ = tmin;
        k_ = 0;
        cover_ = 0;
        for (uint64_t a = active; a; a &= a - 1) {
            const int m = __builtin_ctzll(a);
            cursors_[k_].start(media[size_t(m)], &local[m], tmin, tmax);
            id_[k_++] = m;
        }
    }
    // The next piece [*a, *b) covered by at least one medium; false at the end of the ray.
    bool next(float* a, float* b) {
        for (;;) {
            float end = kInfinity;
            cover_ = 0;
            for (int c = 0; c < k_; ++c) {
                const MajorantSegment* s = cursors_[c].at(t_);
                if (!s) continue;
                if (s->t0 <= t_) {
                    covering_[cover_] = id_[c];
                    minor_[cover_] = s->sigma_minor;
                    major_[cover_++] = s->sigma_major;
                    end = std::min(end, s->t1);
                } else {
                    end = std::min(end, s->t0);
                }
            }
            if (end == kInfinity) return false;
            const float from = t_;
            t_ = end;
            if (cover_ > 0) {
                *a = from, *b = end;
                return true;
            }
        }
    }
    int cover_count() const { return cover_; }
    int covering(int i) const { return covering_[i]; }
    float majorant(int i) const { return major_[i]; }
    float minorant(int i) const { return minor_[i]; }

private:
    SegmentCursor cursors_[64];
    int id_[64];
    int k_ = 0;
    float t_ = 0;
    int covering_[64];
    float major_[64], minor_[64];
    int cover_ = 0;
};

thread_local Ray tl_local[64];

} // namespace

MediumSet::MediumSet(std::vector<const Medium*> media, std::vector<Motion> motion, bool control)
    : media_(std::move(media)), motion_(std::move(motion)), control_(control) {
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
        // A placement that does not change over the shutter (an instance): inverted once.
        fixed_inverse_.emplace_back();
        if (motion_[i].moves() &&
            std::all_of(motion_[i].steps.begin(), motion_[i].steps.end(),
                        [&](const Mat4& s) { return s.m == motion_[i].steps[0].m; })) {
            fixed_ |= uint64_t(1) << i;
            Mat4 inv;
            if (!invert(motion_[i].steps[0], inv))
                throw std::invalid_argument("a medium's placement is singular");
            fixed_inverse_.back() = inv;
        }
        chromatic_ = chromatic_ || m->chromatic();
        emissive_ = emissive_ || m->emissive;
    }
}

Ray MediumSet::local_ray(int m, const Ray& ray) const {
    if (!(moving_ >> m & 1)) return ray;
    if (fixed_ >> m & 1) {
        const Mat4& inv = fixed_inverse_[size_t(m)];
        return {Motion::point(inv, ray.o), Motion::vector(inv, ray.d), ray.time};
    }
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
            const float minor = control_ ? s.sigma_minor : 0.0f;
            return flight.walk(s.t0, s.t1, s.sigma_major, rng, [&](float t) {
                // Decomposition tracking: below the minorant the collision is real whatever
                // the density, so it needs no lookup (the same decision as delta tracking's).
                const float u = rng.uniform() * s.sigma_major;
                if (u < minor ||
                    (++stats.density_lookups, u < med.sigma_t(local.at(t), ray.time))) {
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
    // Several media: the k-way merge of their marches; within each piece the combined majorant
    // is the sum of the segments covering it.
    const Ray* local = local_rays(*this, ray, active);
    thread_local MergedMarch merged;
    merged.start(media_, local, tmin, tmax, active);
    FreeFlight flight(rng);
    float a, e;
    while (merged.next(&a, &e)) {
        float major = 0;
        for (int c = 0; c < merged.cover_count(); ++c) major += merged.majorant(c);
        const bool more = flight.walk(a, e, major, rng, [&](float t) {
            float u = rng.uniform() * major;
            for (int c = 0; c < merged.cover_count(); ++c) {
                const int m = merged.covering(c);
                const float st =
                    control_ && u < merged.minorant(c)
                        ? merged.minorant(c) // a real collision with m: no lookup (see above)
                        : (++stats.density_lookups,
                           media_[size_t(m)]->sigma_t(local[m].at(t), ray.time));
                if (u < st) {
                    ev.collided = true;
                    ev.t = t;
                    ev.medium = m;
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
    const Ray* local = local_rays(*this, ray, active);
    thread_local MergedMarch merged;
    merged.start(media_, local, tmin, tmax, active);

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
    float a, e;
    while (merged.next(&a, &e)) {
        Rgb major(0.0f);
        for (int c = 0; c < merged.cover_count(); ++c)
            major += media_[size_t(merged.covering(c))]->chroma * merged.majorant(c);
        if (is_black(major)) continue;
        float t_prev = a;
        const bool more = major[h] <= 0 || flight.walk(a, e, major[h], rng, [&](float t) {
            flight_factor(major, t - t_prev);
            t_prev = t;
            if (emission) {
                // The tentative collision, of density major[c] under hero c, also samples the
                // emission at p.
                const float m = mean(r_path * factor * major) / major[h];
                for (int c = 0; c < merged.cover_count(); ++c) {
                    const int mi = merged.covering(c);
                    const Medium& med = *media_[size_t(mi)];
                    if (!med.emissive) continue;
                    const Rgb le = med.emission_at(local[mi].at(t), ray.time);
                    if (!is_black(le) && m > 0) emission->add(mi, factor * le / (major[h] * m));
                }
            }
            float u = rng.uniform() * major[h];
            Rgb null = major;
            for (int c = 0; c < merged.cover_count(); ++c) {
                const int mi = merged.covering(c);
                const Medium& med = *media_[size_t(mi)];
                // Below the hero's minorant the collision is real: no lookup (delta_track).
                const bool below = control_ && u < merged.minorant(c) * med.chroma[h];
                const Rgb st = below ? Rgb(0.0f)
                                     : (++stats.density_lookups,
                                        med.chroma * med.sigma_t(local[mi].at(t), ray.time));
                if (below || u < st[h]) {
                    ev.collided = true;
                    ev.t = t;
                    ev.medium = mi;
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
    // Residual ratio tracking (Novak et al. 2014): the segment's minorant is a control
    // extinction whose transmittance exp(-tau_c) is exact; ratio tracking estimates only the
    // residual sigma_t - minorant, against the majorant's excess over the minorant. Where the
    // density is smooth within a majorant cell the residual is small: fewer lookups, and factors
    // near 1. Each channel's factor 1 - chroma_c (sigma_t - minorant) / excess stays in [0, 1]
    // (the largest channel's chroma is 1). Without a control (or a minorant of 0) this is plain
    // ratio tracking.
    Rgb tr(1.0f);
    double tau_c = 0; // the control's optical depth so far (the largest channel's)
    auto control = [&](double tau) {
        const Rgb& c = med.chroma;
        return Rgb(float(std::exp(-tau * c.x)), float(std::exp(-tau * c.y)),
                   float(std::exp(-tau * c.z)));
    };
    // Russian roulette on faint estimates keeps the cost bounded; unbiased.
    auto faint = [&](double tau) {
        if (max_component(tau > 0 ? tr * control(tau) : tr) >= 0.1f) return false;
        if (rng.uniform() < 0.5f) {
            tr = Rgb(0.0f);
            return true;
        }
        tr *= 2;
        return false;
    };
    FreeFlight flight(rng);
    MajorantLambda ratio([&](const MajorantSegment& s) {
        const float minor = control_ ? std::min(s.sigma_minor, s.sigma_major) : 0.0f;
        const float excess = s.sigma_major - minor;
        if (excess > 0 && !flight.walk(s.t0, s.t1, excess, rng, [&](float t) {
                ++stats.density_lookups;
                const float residual = std::max(med.sigma_t(ray.at(t), ray.time) - minor, 0.0f);
                tr *= Rgb(1.0f) - med.chroma * (residual / excess);
                return !faint(tau_c + double(minor) * (t - s.t0));
            }))
            return false;
        if (minor <= 0) return true;
        tau_c += double(minor) * (s.t1 - s.t0);
        return !faint(tau_c);
    });
    med.march(ray, 0.0f, tmax, ratio);
    if (tau_c > 0) tr *= control(tau_c);
    return max(tr, Rgb(0.0f));
}

} // namespace umbra
