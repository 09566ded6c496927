#pragma once
// What the Blender tests measure on images: RGB planes of an EXR part, means over regions and
// 8 x 8 blocks, the centroid of the brightest pixels, and Debian's Blender itself.
#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/io/exr_io.h"
#include "tests/test_support.h"

namespace umbra::test {

inline bool have_blender() {
    std::string out;
    return run_command("command -v blender >/dev/null 2>&1", &out) == 0;
}

// An image's RGB planes, from part `part` of an EXR (the first when empty).
struct RgbImage {
    int w = 0, h = 0;
    std::vector<float> px; // w * h * 3
    float lum(size_t i) const {
        return 0.2126f * px[3 * i] + 0.7152f * px[3 * i + 1] + 0.0722f * px[3 * i + 2];
    }
    float lum(int x, int y) const { return lum(size_t(y) * size_t(w) + size_t(x)); }
    size_t size() const { return size_t(w) * size_t(h); }
};

inline RgbImage rgb_of(const std::string& path, const std::string& part = "") {
    for (const ExrPartData& p : read_exr(path)) {
        if (!part.empty() && p.name != part) continue;
        const Image& img = p.image;
        int ch[3] = {-1, -1, -1};
        for (size_t c = 0; c < img.channel_names.size(); ++c) {
            const char last = img.channel_names[c].back();
            if (last == 'R') ch[0] = int(c);
            if (last == 'G') ch[1] = int(c);
            if (last == 'B') ch[2] = int(c);
        }
        RgbImage out;
        out.w = img.width, out.h = img.height;
        const size_t nc = img.channel_names.size();
        for (size_t i = 0; i < size_t(img.width) * size_t(img.height); ++i)
            for (int c : ch) out.px.push_back(c < 0 ? 0.f : img.data[i * nc + size_t(c)]);
        return out;
    }
    throw std::runtime_error(path + ": no part " + part);
}

// Mean luminance over the pixels where `in` holds (all pixels when empty).
inline double mean_lum(const RgbImage& img, const std::vector<bool>& in = {}) {
    double s = 0, n = 0;
    for (size_t i = 0; i < img.size(); ++i)
        if (in.empty() || in[i]) s += img.lum(i), n += 1;
    return n > 0 ? s / n : 0;
}

// Mean luminance of the 8 x 8 blocks (the last row and column of blocks may be partial).
inline std::vector<double> block_means(const RgbImage& img, int b = 8) {
    std::vector<double> out;
    for (int by = 0; by < img.h; by += b)
        for (int bx = 0; bx < img.w; bx += b) {
            double s = 0, n = 0;
            for (int y = by; y < std::min(img.h, by + b); ++y)
                for (int x = bx; x < std::min(img.w, bx + b); ++x) s += img.lum(x, y), n += 1;
            out.push_back(s / n);
        }
    return out;
}

// The luminance-weighted centroid of the pixels brighter than `threshold`.
struct Centroid {
    double x = 0, y = 0, weight = 0;
};
inline Centroid bright_centroid(const RgbImage& img, float threshold) {
    Centroid c;
    for (int y = 0; y < img.h; ++y)
        for (int x = 0; x < img.w; ++x) {
            const double l = img.lum(x, y);
            if (l <= threshold) continue;
            const double w = l - threshold;
            c.x += w * (x + 0.5), c.y += w * (y + 0.5), c.weight += w;
        }
    if (c.weight > 0) c.x /= c.weight, c.y /= c.weight;
    return c;
}

} // namespace umbra::test
