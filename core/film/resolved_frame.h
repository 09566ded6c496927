#pragma once
// A frame's per-pixel means in the form the EXR writer reads them: the main image and the AOVs
// dense (they are non-zero nearly everywhere), each shadow layer as the list of its non-zero
// pixels. A frame of a thousand layers at 1080p is mostly zeros: held densely it needs tens of
// gigabytes, held so it costs what its non-zero layer pixels cost (docs/architecture.md, "The
// sparse path").
#include <cstdint>
#include <string>
#include <vector>

#include "core/film/frame_buffer.h"

namespace umbra {

struct ResolvedFrame {
    int width = 0, height = 0, num_layers = 0;
    // R, G, B, A, then the AOV channels (those after the layers in the frame's channel order).
    Image base;
    // Layer i (1-based) owns entries [layer_begin[i - 1], layer_begin[i]) of `pixel` (row-major
    // index, increasing) and `rgb` (3 floats per entry). A pixel absent from a layer is 0.
    std::vector<uint64_t> layer_begin = {0};
    std::vector<uint32_t> pixel;
    std::vector<float> rgb;

    size_t layer_entries(int i) const { return size_t(layer_begin[i] - layer_begin[i - 1]); }
    // Rows [y0, y1) of layer i as interleaved RGB (width * (y1 - y0) * 3 floats) into `out`;
    // false, leaving `out` untouched, when they are all zero.
    bool layer_rows(int i, int y0, int y1, float* out) const;
    // Mean of the layer's R, G and B over the frame, summed in the same order as over a dense
    // image (the pruning threshold compares it bit for bit with the dense path).
    double layer_mean(int i) const;
    // The frame channel `c` (of LayerLayout's order) of the base image, or -1 for a layer's.
    int base_channel(int c) const;
    // One layer as a 3-channel image (previews of a few layers).
    Image layer_image(int i) const;
    // Every channel densely, in the frame's channel order (tests, small frames).
    Image dense(std::vector<std::string> channel_names) const;

    // The sparse form of a dense frame image (whose channels are R, G, B, A, 3 per layer, then
    // the AOVs): a pixel is kept in a layer when any of its bits is set.
    static ResolvedFrame from_dense(const Image& image, int num_layers);
};

} // namespace umbra
