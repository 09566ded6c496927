// libFuzzer: arbitrary bytes as a tile result (what a worker uploads and the coordinator spools).
// decode_tile must refuse anything malformed with an error, never read out of bounds, allocate
// without bound or crash; whatever it accepts must encode back to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/film/tile_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    umbra::TileResult tile;
    std::string error;
    if (!umbra::decode_tile(data, size, &tile, &error)) {
        if (error.empty()) std::abort(); // a refusal must say why
        return 0;
    }
    const std::vector<uint8_t> again = umbra::encode_tile(tile);
    if (again.size() != size || !std::equal(again.begin(), again.end(), data)) std::abort();
    return 0;
}
