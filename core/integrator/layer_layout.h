#pragma once
// Which shadow layers exist and where they live. A layer is a non-empty set of casters, written
// as a bit mask over caster indices; mask 0 is the main image. With `max_order` k only layers of
// at most k casters exist. Layer indices are dense: 0 is the main image, 1..num_layers() the
// shadow layers in increasing mask order.
#include <cstdint>
#include <string>
#include <vector>

namespace umbra {

constexpr int kMaxCasters = 16;
constexpr int kMaxDenseCasters = 10; // all 2^N - 1 layers; beyond this, max_order is required

class LayerLayout {
public:
    LayerLayout() : index_(1, 0), masks_(1, 0) {}
    // Throws std::invalid_argument if the layer count would be unreasonable.
    LayerLayout(int num_casters, int max_order);
    int num_casters() const { return num_casters_; }
    int num_layers() const { return int(masks_.size()) - 1; }
    // Dense index of a caster set, or -1 if that layer does not exist (beyond max_order).
    int index(uint32_t mask) const { return index_[mask]; }
    uint32_t mask(int index) const { return masks_[index]; }
    // Channels per pixel in tile sums: main R, G, B, A, then R, G, B per layer.
    int channels() const { return 4 + 3 * num_layers(); }
    static int channel(int layer_index) { return layer_index == 0 ? 0 : 4 + 3 * (layer_index - 1); }

private:
    int num_casters_ = 0;
    std::vector<int> index_;      // by mask
    std::vector<uint32_t> masks_; // by index
};

} // namespace umbra
