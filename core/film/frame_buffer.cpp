#include "core/film/frame_buffer.h"

#include <algorithm>
#include <stdexcept>

#include "core/film/resolved_frame.h"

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

FrameBuffer::FrameBuffer(int width, int height, int channels, int num_layers)
    : width_(width), height_(height), channels_(channels), num_layers_(num_layers),
      base_channels_(channels - 3 * num_layers),
      sums_(size_t(width) * height * (channels - 3 * num_layers), 0.0),
      counts_(size_t(width) * height, 0) {}

void FrameBuffer::merge(const TileResult& tile) {
    const TileTask& t = tile.task;
    const size_t px_count = size_t(t.width()) * t.height();
    if (tile.channels != channels_ || tile.num_layers != num_layers_ || t.x0 < 0 || t.y0 < 0 ||
        t.x1 > width_ || t.y1 > height_ || tile.base_channels != base_channels_ ||
        tile.base_channels < 4 || tile.sums.size() != px_count * tile.base_channels ||
        tile.layer_begin.size() != px_count + 1 || tile.layer_begin.back() != tile.layers.size())
        throw std::invalid_argument("tile result does not fit the frame");
    if (t.x0 >= t.x1 || t.y0 >= t.y1 || t.sample_end <= t.sample_begin || t.sample_begin < 0)
        throw std::invalid_argument("tile result has an empty pixel or sample range");
    for (size_t p = 0; p < px_count; ++p)
        if (tile.layer_begin[p] > tile.layer_begin[p + 1])
            throw std::invalid_argument("tile result's layer index is not ordered");
    for (const LayerSum& l : tile.layers)
        if (l.layer < 1 || int(l.layer) > num_layers_)
            throw std::invalid_argument("tile result names a layer the frame lacks");
    const uint32_t n = uint32_t(t.sample_end - t.sample_begin);
    for (size_t i = 0; i < tile.dropped.size(); ++i)
        if (tile.dropped[i].pixel >= px_count || tile.dropped[i].count > n ||
            (i > 0 && tile.dropped[i].pixel <= tile.dropped[i - 1].pixel))
            throw std::invalid_argument("tile result's dropped samples do not fit the tile");
    for (int y = t.y0; y < t.y1; ++y)
        for (int x = t.x0; x < t.x1; ++x) {
            const size_t p = size_t(y - t.y0) * t.width() + (x - t.x0);
            const double* src = &tile.sums[p * base_channels_];
            double* dst = &sums_[(size_t(y) * width_ + x) * base_channels_];
            for (int c = 0; c < base_channels_; ++c) dst[c] += src[c];
            counts_[size_t(y) * width_ + x] += n;
        }
    // Dropped samples leave the pixel's count: its mean is over the samples that were valid.
    for (const DroppedSamples& d : tile.dropped) {
        const int x = t.x0 + int(d.pixel % uint32_t(t.width())),
                  y = t.y0 + int(d.pixel / uint32_t(t.width()));
        counts_[size_t(y) * width_ + x] -= d.count;
        if (first_dropped_.first < 0 ||
            std::make_pair(y, x) < std::make_pair(first_dropped_.second, first_dropped_.first))
            first_dropped_ = {x, y};
    }
    if (!tile.layers.empty()) chunks_.push_back({t, tile.layer_begin, tile.layers});
    stats_.add(tile.stats);
}

template <class F> void FrameBuffer::for_each_layer_mean(F&& visit) const {
    // Chunks of one pixel (disjoint sample ranges) in sample order, whatever order the tiles
    // arrived in, so the bits do not depend on arrival; a chunk's pixels in order.
    std::vector<const SparseChunk*> order;
    for (const SparseChunk& ch : chunks_) order.push_back(&ch);
    std::stable_sort(order.begin(), order.end(), [](const SparseChunk* a, const SparseChunk* b) {
        return a->task.sample_begin < b->task.sample_begin;
    });
    for (const SparseChunk* chp : order) {
        const SparseChunk& ch = *chp;
        const TileTask& t = ch.task;
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x) {
                const size_t lp = size_t(y - t.y0) * t.width() + (x - t.x0);
                const size_t p = size_t(y) * width_ + x;
                const double inv = counts_[p] ? 1.0 / counts_[p] : 0.0;
                for (uint32_t e = ch.layer_begin[lp]; e < ch.layer_begin[lp + 1]; ++e) {
                    const LayerSum& l = ch.layers[e];
                    const float mean[3] = {float(l.rgb[0] * inv), float(l.rgb[1] * inv),
                                           float(l.rgb[2] * inv)};
                    visit(p, l.layer, mean);
                }
            }
    }
}

Image FrameBuffer::resolve(std::vector<std::string> channel_names) const {
    if (int(channel_names.size()) != channels_)
        throw std::invalid_argument("channel names do not match the frame's channels");
    Image img;
    img.width = width_, img.height = height_;
    img.channel_names = std::move(channel_names);
    img.data.assign(size_t(width_) * height_ * channels_, 0.0f);
    const int layer_end = 4 + 3 * num_layers_; // frame channels after the layers: AOVs
    for (size_t p = 0; p < counts_.size(); ++p) {
        const double inv = counts_[p] ? 1.0 / counts_[p] : 0.0;
        float* out = &img.data[p * channels_];
        const double* b = &sums_[p * base_channels_];
        for (int c = 0; c < 4; ++c) out[c] = float(b[c] * inv);
        for (int c = 4; c < base_channels_; ++c) out[layer_end + c - 4] = float(b[c] * inv);
    }
    for_each_layer_mean([&](size_t p, uint32_t layer, const float mean[3]) {
        // Chunks of one pixel come from disjoint sample ranges: add their means.
        float* d = &img.data[p * channels_ + 4 + 3 * (layer - 1)];
        for (int c = 0; c < 3; ++c) d[c] += mean[c];
    });
    return img;
}

ResolvedFrame FrameBuffer::resolve_sparse(const std::vector<std::string>& channel_names) const {
    if (int(channel_names.size()) != channels_)
        throw std::invalid_argument("channel names do not match the frame's channels");
    ResolvedFrame f;
    f.width = width_, f.height = height_, f.num_layers = num_layers_;
    const int layer_end = 4 + 3 * num_layers_;
    f.base.width = width_, f.base.height = height_;
    for (int c = 0; c < channels_; ++c)
        if (c < 4 || c >= layer_end) f.base.channel_names.push_back(channel_names[size_t(c)]);
    f.base.data.assign(size_t(width_) * height_ * base_channels_, 0.0f);
    for (size_t p = 0; p < counts_.size(); ++p) {
        const double inv = counts_[p] ? 1.0 / counts_[p] : 0.0;
        float* out = &f.base.data[p * base_channels_];
        const double* b = &sums_[p * base_channels_];
        for (int c = 0; c < base_channels_; ++c) out[c] = float(b[c] * inv);
    }
    // Each layer's contributions in the order resolve() adds them (for_each_layer_mean), then
    // stably sorted by pixel and summed from 0 per pixel: the
    // same float additions in the same order, so the same bits.
    struct Entry {
        uint32_t pixel;
        float rgb[3];
    };
    std::vector<std::vector<Entry>> per_layer(static_cast<size_t>(num_layers_));
    for_each_layer_mean([&](size_t p, uint32_t layer, const float mean[3]) {
        per_layer[layer - 1].push_back({uint32_t(p), {mean[0], mean[1], mean[2]}});
    });
    for (std::vector<Entry>& entries : per_layer) {
        if (!std::is_sorted(entries.begin(), entries.end(),
                            [](const Entry& a, const Entry& b) { return a.pixel < b.pixel; }))
            std::stable_sort(entries.begin(), entries.end(),
                             [](const Entry& a, const Entry& b) { return a.pixel < b.pixel; });
        for (size_t e = 0; e < entries.size();) {
            float sum[3] = {0.0f, 0.0f, 0.0f};
            const uint32_t p = entries[e].pixel;
            for (; e < entries.size() && entries[e].pixel == p; ++e)
                for (int c = 0; c < 3; ++c) sum[c] += entries[e].rgb[c];
            f.pixel.push_back(p);
            f.rgb.insert(f.rgb.end(), sum, sum + 3);
        }
        f.layer_begin.push_back(f.pixel.size());
        std::vector<Entry>().swap(entries); // freed as it goes: peak = the frame's entries once
    }
    return f;
}

} // namespace umbra
