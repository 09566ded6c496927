#pragma once
// Piecewise-constant 1D and 2D distributions for importance sampling (area-light triangles,
// environment maps, filter tables).
#include <cstddef>
#include <vector>

#include "core/math/vec3.h"

namespace umbra {

class Distribution1D {
public:
    Distribution1D() = default;
    explicit Distribution1D(std::vector<float> weights);
    size_t size() const { return func_.size(); }
    float integral() const { return integral_; }
    // Continuous sample in [0, 1); `pdf` is the density with respect to [0, 1), `index` the bin.
    float sample_continuous(float u, float* pdf, size_t* index = nullptr) const;
    // Discrete sample; `pmf` is the bin's probability.
    size_t sample_discrete(float u, float* pmf) const;
    float pmf(size_t i) const { return integral_ > 0 ? func_[i] / (integral_ * size()) : 0.0f; }
    float func(size_t i) const { return func_[i]; }

private:
    std::vector<float> func_, cdf_;
    float integral_ = 0;
};

class Distribution2D {
public:
    Distribution2D() = default;
    // `weights` is row-major, height rows of width values; rows are the v axis.
    Distribution2D(const std::vector<float>& weights, int width, int height);
    Vec2 sample(Vec2 u, float* pdf) const;
    float pdf(Vec2 p) const;

private:
    std::vector<Distribution1D> conditional_;
    Distribution1D marginal_;
};

} // namespace umbra
