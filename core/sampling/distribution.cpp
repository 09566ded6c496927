#include "core/sampling/distribution.h"

#include <algorithm>

namespace umbra {

Distribution1D::Distribution1D(std::vector<float> weights) : func_(std::move(weights)) {
    const size_t n = func_.size();
    cdf_.resize(n + 1);
    cdf_[0] = 0;
    double acc = 0;
    for (size_t i = 0; i < n; ++i) {
        acc += std::max(func_[i], 0.0f) / static_cast<double>(n);
        cdf_[i + 1] = static_cast<float>(acc);
    }
    integral_ = static_cast<float>(acc);
    if (acc == 0)
        for (size_t i = 1; i <= n; ++i) cdf_[i] = static_cast<float>(i) / n;
    else
        for (size_t i = 1; i <= n; ++i) cdf_[i] /= static_cast<float>(acc);
    if (n) cdf_[n] = 1;
}

static size_t find_interval(const std::vector<float>& cdf, float u) {
    // Largest i with cdf[i] <= u, clamped to a valid bin.
    const auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
    const size_t i = static_cast<size_t>(std::max<std::ptrdiff_t>(0, (it - cdf.begin()) - 1));
    return std::min(i, cdf.size() - 2);
}

float Distribution1D::sample_continuous(float u, float* pdf, size_t* index) const {
    const size_t i = find_interval(cdf_, u);
    if (index) *index = i;
    const float width = cdf_[i + 1] - cdf_[i];
    float du = width > 0 ? (u - cdf_[i]) / width : 0.5f;
    if (pdf) *pdf = integral_ > 0 ? func_[i] / integral_ : 1.0f;
    return std::min((i + du) / static_cast<float>(size()), 0x1.fffffep-1f);
}

size_t Distribution1D::sample_discrete(float u, float* pmf_out) const {
    const size_t i = find_interval(cdf_, u);
    if (pmf_out) *pmf_out = integral_ > 0 ? pmf(i) : 1.0f / size();
    return i;
}

Distribution2D::Distribution2D(const std::vector<float>& weights, int width, int height) {
    std::vector<float> row_integrals(height);
    conditional_.reserve(height);
    for (int v = 0; v < height; ++v) {
        conditional_.emplace_back(
            std::vector<float>(weights.begin() + v * width, weights.begin() + (v + 1) * width));
        row_integrals[v] = conditional_.back().integral();
    }
    marginal_ = Distribution1D(std::move(row_integrals));
}

Vec2 Distribution2D::sample(Vec2 u, float* pdf) const {
    float pv = 0, pu = 0;
    size_t row = 0;
    const float v = marginal_.sample_continuous(u.y, &pv, &row);
    const float x = conditional_[row].sample_continuous(u.x, &pu);
    *pdf = pv * pu;
    return {x, v};
}

float Distribution2D::pdf(Vec2 p) const {
    const size_t h = conditional_.size(), w = conditional_[0].size();
    const size_t iv = std::min(static_cast<size_t>(p.y * h), h - 1);
    const size_t iu = std::min(static_cast<size_t>(p.x * w), w - 1);
    if (marginal_.integral() <= 0) return 0;
    return conditional_[iv].func(iu) / marginal_.integral();
}

} // namespace umbra
