#pragma once
// Free-flight sampling and transmittance estimation over the scene's media.
#include <cstdint>
#include <vector>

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

class MediumSet {
public:
    // Media are owned by the scene; the set only indexes them.
    explicit MediumSet(std::vector<const Medium*> media);
    size_t size() const { return media_.size(); }
    const Medium& medium(int i) const { return *media_[i]; }

    // Delta tracking along (tmin, tmax) against the sum of the majorants of every medium the ray is
    // in; at a tentative collision, medium m is chosen with probability sigma_t,m / majorant and
    // the rest is a null collision. Media whose bit is set in `ignore` contribute only nulls
    // (they are not even looked at). Returns the first real collision, if any.
    MediumEvent delta_track(const Ray& ray, float tmin, float tmax, uint64_t ignore, Pcg32& rng,
                            TrackingStats& stats) const;

    // Transmittance of medium m alone along (0, tmax): exact for homogeneous media, ratio
    // tracking against the medium's own majorants otherwise. Unbiased either way.
    float transmittance(int m, const Ray& ray, float tmax, Pcg32& rng, TrackingStats& stats) const;

    // Bit mask of the media whose bounds the segment touches.
    uint64_t overlapping(const Ray& ray, float tmax) const;

private:
    std::vector<const Medium*> media_;
    std::vector<Bounds3> bounds_;
};

} // namespace umbra
