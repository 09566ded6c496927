#pragma once
// The default sampler: padded, Owen-scrambled Sobol (0,2)-sequence points (Burley 2020, "Practical
// Hash-based Owen Scrambling"). Each pair of dimensions draws from the 2D Sobol sequence, with the
// sample index shuffled and the values scrambled by hashes of (pixel, dimension), so dimensions
// are decorrelated and the sampler needs no tables of direction numbers. Dimensions whose number
// is not known in advance (free-flight distances in media, Russian roulette) use `rng()`.
#include <cstdint>

#include "core/math/vec3.h"
#include "core/sampling/rng.h"

namespace umbra {

// Stratification matters most for the first few bounces (camera, lens, then per bounce: light
// choice, light point, lobe, direction); past this many dimensions the sampler draws from the
// sample's PCG stream (render.sobol_dimensions, bench/RESULTS.md "Sobol dimensions").
constexpr uint32_t kDefaultSobolDimensions = 16;

struct SampleKey {
    uint64_t seed = 0; // scene seed
    int frame = 0;
    int px = 0, py = 0;
    uint32_t index = 0; // sample index within the pixel
    uint32_t sobol_dimensions = kDefaultSobolDimensions;
};

class Sampler {
public:
    explicit Sampler(const SampleKey& key);
    float get1d();
    Vec2 get2d();
    // The camera path's shutter position: stratified over the pixel's samples (an Owen-scrambled
    // van der Corput point of its own) and outside the numbered dimensions, so a scene that does
    // not move renders the same numbers with or without a shutter.
    float time1d() const;
    Pcg32& rng() { return rng_; }
    // The next numbered dimension. A path that splits (docs/estimator.md §2.2) rewinds it, so
    // each branch draws its events from the same stratified dimensions.
    uint32_t dimension() const { return dimension_; }
    void set_dimension(uint32_t d) { dimension_ = d; }

private:
    uint64_t pixel_hash_;
    uint32_t index_;
    uint32_t dimension_ = 0;
    uint32_t sobol_dimensions_;
    Pcg32 rng_;
};

} // namespace umbra
