#include "core/film/frame_buffer.h"

#include <algorithm>
#include <stdexcept>

namespace umbra {

std::vector<TileTask> make_tile_tasks(int frame, int x0, int y0, int x1, int y1, int tile_size,
                                      int spp) {
    std::vector<TileTask> tasks;
    for (int y = y0; y < y1; y += tile_size)
        for (int x = x0; x < x1; x += tile_size) {
            TileTask t;
            t.frame = frame;
            t.x0 = x, t.y0 = y;
            t.x1 = std::min(x + tile_size, x1), t.y1 = std::min(y + tile_size, y1);
            t.sample_begin = 0, t.sample_end = spp;
            tasks.push_back(t);
        }
    return tasks;
}

FrameBuffer::FrameBuffer(int width, int height, int channels)
    : width_(width), height_(height), channels_(channels),
      sums_(size_t(width) * height * channels, 0.0), counts_(size_t(width) * height, 0) {}

void FrameBuffer::merge(const TileResult& tile) {
    const TileTask& t = tile.task;
    if (tile.channels != channels_ || t.x0 < 0 || t.y0 < 0 || t.x1 > width_ || t.y1 > height_ ||
        tile.sums.size() != size_t(t.width()) * t.height() * channels_)
        throw std::invalid_argument("tile result does not fit the frame");
    const uint32_t n = uint32_t(t.sample_end - t.sample_begin);
    for (int y = t.y0; y < t.y1; ++y)
        for (int x = t.x0; x < t.x1; ++x) {
            const size_t src = (size_t(y - t.y0) * t.width() + (x - t.x0)) * channels_;
            const size_t dst = (size_t(y) * width_ + x) * channels_;
            for (int c = 0; c < channels_; ++c) sums_[dst + c] += tile.sums[src + c];
            counts_[size_t(y) * width_ + x] += n;
        }
    stats_.add(tile.stats);
}

Image FrameBuffer::resolve(std::vector<std::string> channel_names) const {
    if (int(channel_names.size()) != channels_)
        throw std::invalid_argument("channel names do not match the frame's channels");
    Image img;
    img.width = width_, img.height = height_;
    img.channel_names = std::move(channel_names);
    img.data.resize(sums_.size());
    for (size_t p = 0; p < counts_.size(); ++p) {
        const double inv = counts_[p] ? 1.0 / counts_[p] : 0.0;
        for (int c = 0; c < channels_; ++c)
            img.data[p * channels_ + c] = float(sums_[p * channels_ + c] * inv);
    }
    return img;
}

} // namespace umbra
