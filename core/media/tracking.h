#pragma once
// Free-flight sampling and transmittance estimation over the scene's media.
#include <cstdint>
#include <vector>

#include "core/math/motion.h"
#include "core/media/medium.h"
#include "core/sampling/rng.h"

namespace umbra {

struct MediumEvent {
    bool collided = false;
    float t = 0;
    int medium = -1; // index into the media list
};

struct TrackingStats {
    uint64_t density_lookups = 0;
};

// Spectral MIS over colour channels for chromatic media (docs/estimator.md §2.1). A path picks a
// hero channel whose extinction samples its free flights; `r` holds the path's pdfs under each
// channel as hero, relative to the hero's. Tracking returns the factors its stretch contributes
// to the throughput and to r; the path tracer renormalises so that mean(r) = 1, which makes its
// throughput the balance-heuristic estimate and nothing else has to know.
struct SpectralTrack {
    int hero = 0;
    Rgb r_path{1.0f}; // in: the path's r (mean 1)
    // out: the stretch's factor, the same for the throughput and for r (each event multiplies
    // the path's measurement and its pdf under channel c by functions of the same form).
    Rgb factor{1.0f};
};

// Emission of emissive media gathered along a tracked stretch, one sum per medium, relative to
// the path throughput at the stretch's start (the tentative-collision estimator: each tentative
// collision adds emission / majorant, so thin flames are estimated without a real collision).
struct EmissionGather {
    uint64_t media = 0; // media that added something
    Rgb value[64];
    void add(int m, const Rgb& v) {
        if (!(media >> m & 1)) value[m] = Rgb(0.0f), media |= uint64_t(1) << m;
        value[m] += v;
    }
};

class MediumSet {
public:
    // Media are owned by the scene; the set only indexes them (one medium may be listed several
    // times: instances). `motion` (empty, or one per medium) places and moves media within the
    // shutter: the set looks them up where they are at the ray's time, by taking the ray into
    // the medium as built.
    // `control` (render.control_extinction): use the media's minorants as control extinctions,
    // in free flights (decomposition tracking: no lookup below the minorant, the same samples)
    // and in transmittance (residual ratio tracking). Off: delta and ratio tracking alone.
    explicit MediumSet(std::vector<const Medium*> media, std::vector<Motion> motion = {},
                       bool control = true);
    size_t size() const { return media_.size(); }
    const Medium& medium(int i) const { return *media_[i]; }

    // Delta tracking along (tmin, tmax) against the sum of the majorants of every medium the ray is
    // in; at a tentative collision, medium m is chosen with probability sigma_t,m / majorant and
    // the rest is a null collision. Media whose bit is set in `ignore` contribute only nulls
    // (they are not even looked at). Returns the first real collision, if any.
    // With `spectral` (needed when chromatic() is true) the hero channel samples and the factors
    // are returned; with `emission`, emissive media's emission along the stretch is gathered.
    MediumEvent delta_track(const Ray& ray, float tmin, float tmax, uint64_t ignore, Pcg32& rng,
                            TrackingStats& stats, SpectralTrack* spectral = nullptr,
                            EmissionGather* emission = nullptr) const;

    // Transmittance of medium m alone along (0, tmax), per channel: exact for homogeneous media,
    // residual ratio tracking against the medium's own minorants and majorants otherwise.
    // Unbiased either way.
    Rgb transmittance(int m, const Ray& ray, float tmax, Pcg32& rng, TrackingStats& stats) const;

    bool chromatic() const { return chromatic_; }
    bool emissive() const { return emissive_; }

    // Bit mask of the media whose bounds the segment touches.
    uint64_t overlapping(const Ray& ray, float tmax) const;

    // Medium m's scattering albedo at the point at distance t along the ray.
    Rgb albedo_at(int m, const Ray& ray, float t) const;
    // The ray in medium m's frame as built for the frame (same t, same points): itself unless
    // the medium moves.
    Ray local_ray(int m, const Ray& ray) const;

private:
    MediumEvent track_general(const Ray& ray, float tmin, float tmax, uint64_t active, Pcg32& rng,
                              TrackingStats& stats, SpectralTrack* spectral,
                              EmissionGather* emission) const;

    std::vector<const Medium*> media_;
    std::vector<Motion> motion_;
    uint64_t moving_ = 0, fixed_ = 0; // fixed: placed, the same over the shutter
    std::vector<Mat4> fixed_inverse_;
    std::vector<Bounds3> bounds_; // world bounds over the whole shutter
    bool chromatic_ = false, emissive_ = false;
    bool control_ = true;
};

} // namespace umbra
