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
    constexpr int kBins = 4096, kTable = 512;
    std::vector<double> cdf(kBins + 1, 0.0);
    for (int i = 0; i < kBins; ++i) {
        const float x = -radius + (i + 0.5f) * (2 * radius / kBins);
        cdf[i + 1] = cdf[i] + filter_eval_1d(type, x, radius);
    }
    for (double& c : cdf) c /= cdf[kBins];
    inverse_cdf_.resize(kTable + 1);
    int bin = 0;
    for (int k = 0; k <= kTable; ++k) {
        const double u = double(k) / kTable;
        while (bin < kBins - 1 && cdf[bin + 1] < u) ++bin;
        const double w = cdf[bin + 1] - cdf[bin];
        const double f = w > 0 ? std::clamp((u - cdf[bin]) / w, 0.0, 1.0) : 0.5;
        inverse_cdf_[k] = float(-radius + (bin + f) * (2 * radius / kBins));
    }
}

float FilterSampler::sample_1d(float u) const {
    if (box_) return (2 * u - 1) * radius_;
    const float x = u * float(inverse_cdf_.size() - 1);
    const size_t i = std::min(size_t(x), inverse_cdf_.size() - 2);
    const float f = x - float(i);
    return inverse_cdf_[i] * (1 - f) + inverse_cdf_[i + 1] * f;
}

Vec2 FilterSampler::sample(Vec2 u) const {
    return {sample_1d(u.x), sample_1d(u.y)};
}

} // namespace umbra
