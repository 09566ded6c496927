// Writes small valid tile results as the tile decoder fuzzer's seed corpus: the fuzzer starts
// from the real format's shapes (no layers, sparse layers, AOV channels) instead of from noise.
#include <cstdio>
#include <fstream>
#include <string>

#include "core/film/tile_codec.h"

namespace {

umbra::TileResult make(int w, int h, int num_layers, int aovs, int layers_per_pixel) {
    umbra::TileResult t;
    t.task = {7, 16, 32, 16 + w, 32 + h, 0, 4};
    t.num_layers = num_layers;
    t.base_channels = umbra::kMainChannels + aovs;
    t.channels = t.base_channels + 3 * num_layers;
    t.stats.samples = uint64_t(w) * h * 4;
    t.stats.rays = t.stats.samples * 3;
    t.stats.seconds = 0.125;
    for (int p = 0; p < w * h; ++p) {
        for (int c = 0; c < t.base_channels; ++c) t.sums.push_back(0.25 * (p + 1) + c);
        t.layer_begin.push_back(uint32_t(t.layers.size()));
        for (int l = 1; l <= std::min(layers_per_pixel, num_layers); ++l)
            t.layers.push_back({uint32_t(l), {0.5 * l, 0.25, double(p)}});
    }
    t.layer_begin.push_back(uint32_t(t.layers.size()));
    return t;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_tile_seeds DIR\n");
        return 2;
    }
    const std::string dir = argv[1];
    const struct {
        const char* name;
        umbra::TileResult tile;
    } seeds[] = {
        {"plain_1x1", make(1, 1, 0, 0, 0)},
        {"plain_4x2", make(4, 2, 0, 0, 0)},
        {"layers_3x3", make(3, 3, 3, 0, 2)},
        {"aovs_layers_2x2", make(2, 2, 7, 4, 3)},
    };
    for (const auto& s : seeds) {
        const auto bytes = umbra::encode_tile(s.tile);
        std::ofstream(dir + "/" + s.name, std::ios::binary)
            .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }
    return 0;
}
