#pragma once
#include <string>
#include <vector>

#include "core/film/tile.h"

namespace umbra {

// A finished image: interleaved float channels, full resolution (pixels outside the crop are 0).
struct Image {
    int width = 0, height = 0;
    std::vector<std::string> channel_names;
    std::vector<float> data;
    int channels() const { return int(channel_names.size()); }
    float at(int x, int y, int c) const { return data[(size_t(y) * width + x) * channels() + c]; }
};

// Accumulates tile results for one frame. Merging is addition of sums plus sample counts, so the
// order in which tiles arrive never changes the result.
class FrameBuffer {
public:
    FrameBuffer(int width, int height, int channels);
    void merge(const TileResult& tile);
    // Divides each pixel's sums by its sample count.
    Image resolve(std::vector<std::string> channel_names) const;
    const RenderStats& stats() const { return stats_; }
    int width() const { return width_; }
    int height() const { return height_; }

private:
    int width_, height_, channels_;
    std::vector<double> sums_;
    std::vector<uint32_t> counts_;
    RenderStats stats_;
};

} // namespace umbra
