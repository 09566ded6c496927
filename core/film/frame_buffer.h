#pragma once
#include <string>
#include <utility>
#include <vector>

#include "core/film/tile.h"

namespace umbra {

struct ResolvedFrame;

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
    // `num_layers` of the `channels` are shadow layers (3 each, after main R, G, B, A): they are
    // kept sparse, as the tiles delivered them, and made dense only by resolve().
    FrameBuffer(int width, int height, int channels, int num_layers = 0);
    void merge(const TileResult& tile);
    // Divides each pixel's sums by its sample count, every channel dense (tests, small frames:
    // W x H x channels floats).
    Image resolve(std::vector<std::string> channel_names) const;
    // The same means with the layers left sparse (what frames are written from): bit for bit
    // the values resolve() gives. `channel_names` are the frame's, as for resolve().
    ResolvedFrame resolve_sparse(const std::vector<std::string>& channel_names) const;
    const RenderStats& stats() const { return stats_; }
    // The first pixel (in row-major order) that dropped a NaN/inf sample, or {-1, -1}.
    std::pair<int, int> first_dropped_pixel() const { return first_dropped_; }
    int width() const { return width_; }
    int height() const { return height_; }

private:
    struct SparseChunk {
        TileTask task;
        std::vector<uint32_t> layer_begin;
        std::vector<LayerSum> layers;
    };
    // visit(pixel, layer, mean of the chunk's samples) for every layer sum, in the canonical
    // order both resolves add them.
    template <class F> void for_each_layer_mean(F&& visit) const;
    int width_, height_, channels_, num_layers_, base_channels_;
    std::vector<double> sums_; // main + AOV channels, dense
    std::vector<uint32_t> counts_;
    std::vector<SparseChunk> chunks_;
    RenderStats stats_;
    std::pair<int, int> first_dropped_{-1, -1};
};

} // namespace umbra
