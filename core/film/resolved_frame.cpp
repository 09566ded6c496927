#include "core/film/resolved_frame.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace umbra {

bool ResolvedFrame::layer_rows(int i, int y0, int y1, float* out) const {
    const uint32_t first = uint32_t(y0) * uint32_t(width), last = uint32_t(y1) * uint32_t(width);
    const uint32_t* begin = pixel.data() + layer_begin[i - 1];
    const uint32_t* end = pixel.data() + layer_begin[i];
    const uint32_t* lo = std::lower_bound(begin, end, first);
    const uint32_t* hi = std::lower_bound(lo, end, last);
    if (lo == hi) return false;
    std::fill(out, out + size_t(last - first) * 3, 0.0f);
    for (const uint32_t* p = lo; p < hi; ++p) {
        const float* src = &rgb[size_t(p - pixel.data()) * 3];
        float* dst = out + size_t(*p - first) * 3;
        dst[0] = src[0], dst[1] = src[1], dst[2] = src[2];
    }
    return true;
}

double ResolvedFrame::layer_mean(int i) const {
    double s = 0;
    for (uint64_t e = layer_begin[i - 1]; e < layer_begin[i]; ++e)
        for (int c = 0; c < 3; ++c) s += rgb[e * 3 + c];
    const size_t n = size_t(width) * size_t(height);
    return n ? s / double(3 * n) : 0.0;
}

int ResolvedFrame::base_channel(int c) const {
    if (c < 4) return c;
    const int after_layers = 4 + 3 * num_layers;
    return c < after_layers ? -1 : 4 + (c - after_layers);
}

Image ResolvedFrame::layer_image(int i) const {
    Image img;
    img.width = width, img.height = height;
    img.channel_names = {"R", "G", "B"};
    img.data.assign(size_t(width) * height * 3, 0.0f);
    if (height > 0) layer_rows(i, 0, height, img.data.data());
    return img;
}

Image ResolvedFrame::dense(std::vector<std::string> channel_names) const {
    const int channels = base.channels() + 3 * num_layers;
    if (int(channel_names.size()) != channels)
        throw std::invalid_argument("channel names do not match the frame's channels");
    Image img;
    img.width = width, img.height = height;
    img.channel_names = std::move(channel_names);
    img.data.assign(size_t(width) * height * channels, 0.0f);
    const int after_layers = 4 + 3 * num_layers;
    for (size_t p = 0; p < size_t(width) * height; ++p) {
        const float* b = &base.data[p * base.channels()];
        float* o = &img.data[p * channels];
        for (int c = 0; c < 4; ++c) o[c] = b[c];
        for (int c = 4; c < base.channels(); ++c) o[after_layers + c - 4] = b[c];
    }
    for (int i = 1; i <= num_layers; ++i)
        for (uint64_t e = layer_begin[i - 1]; e < layer_begin[i]; ++e)
            for (int c = 0; c < 3; ++c)
                img.data[size_t(pixel[e]) * channels + 4 + 3 * (i - 1) + c] = rgb[e * 3 + c];
    return img;
}

ResolvedFrame ResolvedFrame::from_dense(const Image& image, int num_layers) {
    const int channels = image.channels();
    if (channels < 4 + 3 * num_layers)
        throw std::invalid_argument("the image has fewer channels than its layers need");
    ResolvedFrame f;
    f.width = image.width, f.height = image.height, f.num_layers = num_layers;
    const int after_layers = 4 + 3 * num_layers;
    f.base.width = image.width, f.base.height = image.height;
    for (int c = 0; c < channels; ++c)
        if (c < 4 || c >= after_layers)
            f.base.channel_names.push_back(image.channel_names[size_t(c)]);
    const int nb = f.base.channels();
    const size_t n = size_t(image.width) * image.height;
    f.base.data.resize(n * nb);
    for (size_t p = 0; p < n; ++p) {
        const float* src = &image.data[p * channels];
        float* dst = &f.base.data[p * nb];
        for (int c = 0; c < 4; ++c) dst[c] = src[c];
        for (int c = after_layers; c < channels; ++c) dst[4 + c - after_layers] = src[c];
    }
    for (int i = 1; i <= num_layers; ++i) {
        for (size_t p = 0; p < n; ++p) {
            const float* v = &image.data[p * channels + 4 + 3 * (i - 1)];
            uint32_t bits[3];
            std::memcpy(bits, v, sizeof bits);
            if ((bits[0] | bits[1] | bits[2]) == 0) continue;
            f.pixel.push_back(uint32_t(p));
            f.rgb.insert(f.rgb.end(), v, v + 3);
        }
        f.layer_begin.push_back(f.pixel.size());
    }
    return f;
}

} // namespace umbra
