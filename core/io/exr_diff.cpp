#include "core/io/exr_diff.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace umbra {
namespace {

const ExrPartData* find_part(const std::vector<ExrPartData>& parts, const std::string& name) {
    for (const ExrPartData& p : parts)
        if (p.name == name) return &p;
    return nullptr;
}

PartDiff diff_part(const ExrPartData& a, const ExrPartData& b) {
    PartDiff d;
    d.name = a.name;
    if (a.image.width != b.image.width || a.image.height != b.image.height) {
        d.comparable = false;
        d.problem = "size " + std::to_string(a.image.width) + "x" + std::to_string(a.image.height) +
                    " vs " + std::to_string(b.image.width) + "x" + std::to_string(b.image.height);
        return d;
    }
    if (a.image.channel_names != b.image.channel_names) {
        d.comparable = false;
        d.problem = "different channels";
        return d;
    }
    const int nc = a.image.channels();
    const size_t n = a.image.data.size();
    double se = 0, ref_sq = 0, peak = 0;
    for (size_t i = 0; i < n; ++i) {
        const double x = a.image.data[i], y = b.image.data[i];
        const double e = std::abs(x - y);
        // NaN on either side is the largest possible error, not a silent pass.
        const double err = std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
        se += err * err;
        ref_sq += std::isfinite(y) ? y * y : 0;
        peak = std::max(peak, std::isfinite(y) ? std::abs(y) : 0.0);
        if (err > d.max_abs) {
            d.max_abs = err;
            const size_t px = nc ? i / size_t(nc) : 0;
            d.max_x = int(px % size_t(a.image.width));
            d.max_y = int(px / size_t(a.image.width));
            d.max_channel = nc ? a.image.channel_names[i % size_t(nc)] : "";
        }
    }
    d.rmse = n ? std::sqrt(se / double(n)) : 0;
    const double ref_rms = n ? std::sqrt(ref_sq / double(n)) : 0;
    d.relative_rmse = ref_rms > 0 ? d.rmse / ref_rms : (d.rmse > 0 ? INFINITY : 0);
    d.psnr = d.rmse > 0 ? 20 * std::log10((peak > 0 ? peak : 1) / d.rmse) : INFINITY;
    return d;
}

} // namespace

std::vector<PartDiff> diff_exr_parts(const std::vector<ExrPartData>& a,
                                     const std::vector<ExrPartData>& b) {
    std::vector<PartDiff> out;
    for (const ExrPartData& pa : a) {
        const ExrPartData* pb = find_part(b, pa.name);
        if (!pb) {
            PartDiff d;
            d.name = pa.name;
            d.comparable = false;
            d.problem = "only in A";
            out.push_back(d);
            continue;
        }
        out.push_back(diff_part(pa, *pb));
    }
    for (const ExrPartData& pb : b)
        if (!find_part(a, pb.name)) {
            PartDiff d;
            d.name = pb.name;
            d.comparable = false;
            d.problem = "only in B";
            out.push_back(d);
        }
    return out;
}

Image error_heat_map(const ExrPartData& a, const ExrPartData& b) {
    Image m;
    m.width = a.image.width;
    m.height = a.image.height;
    m.channel_names = {"R", "G", "B"};
    const int nc = a.image.channels();
    const size_t px = size_t(m.width) * m.height;
    std::vector<double> err(px, 0);
    double top = 0;
    for (size_t p = 0; p < px; ++p) {
        double s = 0;
        for (int c = 0; c < nc; ++c) {
            const double e = std::abs(double(a.image.data[p * nc + c]) - b.image.data[p * nc + c]);
            s += std::isfinite(e) ? e : 1e30;
        }
        err[p] = nc ? s / nc : 0;
        top = std::max(top, err[p]);
    }
    // Scaled to the 99th percentile of the errors: one firefly must not leave the rest black.
    if (px > 0) {
        std::vector<double> sorted = err;
        const size_t k = std::min(px - 1, size_t(0.99 * double(px)));
        std::nth_element(sorted.begin(), sorted.begin() + long(k), sorted.end());
        if (sorted[k] > 0) top = sorted[k];
    }
    m.data.resize(px * 3);
    for (size_t p = 0; p < px; ++p) {
        // Black -> red -> yellow -> white as the error goes from 0 to the scale.
        const float t = top > 0 ? float(std::min(1.0, err[p] / top)) : 0.0f;
        m.data[p * 3 + 0] = std::min(1.0f, 3 * t);
        m.data[p * 3 + 1] = std::clamp(3 * t - 1, 0.0f, 1.0f);
        m.data[p * 3 + 2] = std::clamp(3 * t - 2, 0.0f, 1.0f);
    }
    return m;
}

} // namespace umbra
