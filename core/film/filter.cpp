#include "core/film/filter.h"

#include <algorithm>
#include <cmath>

namespace umbra {

float filter_eval_1d(FilterType type, float x, float radius) {
    x = std::fabs(x);
    if (x > radius) return 0;
    switch (type) {
    case FilterType::Box:
        return 1;
    case FilterType::Gaussian: {
        // sigma = radius / 3, shifted so the filter reaches zero at the radius.
        const float sigma = radius / 3;
        const auto g = [&](float v) { return std::exp(-v * v / (2 * sigma * sigma)); };
        return std::max(0.0f, g(x) - g(radius));
    }
    case FilterType::BlackmanHarris: {
        const float t = 0.5f + 0.5f * x / radius; // window over [0, 1], peak at 0.5
        const float a0 = 0.35875f, a1 = 0.48829f, a2 = 0.14128f, a3 = 0.01168f;
        return std::max(0.0f, a0 - a1 * std::cos(2 * kPi * t) + a2 * std::cos(4 * kPi * t) -
                                  a3 * std::cos(6 * kPi * t));
    }
    }
    return 0;
}

FilterSampler::FilterSampler(FilterType type, float radius)
    : radius_(radius), box_(type == FilterType::Box) {
    if (box_) return;
    constexpr int kBins = 1024;
    cdf_.resize(kBins + 1);
    cdf_[0] = 0;
    double acc = 0;
    for (int i = 0; i < kBins; ++i) {
        const float x = -radius + (i + 0.5f) * (2 * radius / kBins);
        acc += filter_eval_1d(type, x, radius);
        cdf_[i + 1] = float(acc);
    }
    for (float& c : cdf_) c = float(c / acc);
}

float FilterSampler::sample_1d(float u) const {
    if (box_) return (2 * u - 1) * radius_;
    const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), u);
    const size_t i =
        std::min<size_t>(std::max<std::ptrdiff_t>(0, it - cdf_.begin() - 1), cdf_.size() - 2);
    const float w = cdf_[i + 1] - cdf_[i];
    const float f = w > 0 ? (u - cdf_[i]) / w : 0.5f;
    const float bins = float(cdf_.size() - 1);
    return -radius_ + (float(i) + f) * (2 * radius_ / bins);
}

Vec2 FilterSampler::sample(Vec2 u) const {
    return {sample_1d(u.x), sample_1d(u.y)};
}

} // namespace umbra
