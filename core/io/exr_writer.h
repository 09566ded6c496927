#pragma once
// Multi-part OpenEXR written part by part and chunk by chunk from sources that produce their
// rows on demand, so a frame is never held whole (a thousand layers at 1080p would be tens of
// gigabytes). A chunk whose samples all have one value (the zero chunks of a layer that is
// empty there, the ones of its shadow ratio) is compressed once per file and its bytes reused:
// an empty part costs a copy of one small compressed block per chunk, not a compression of
// zeros. Uses OpenEXR's Core library, whose headers stay in exr_writer.cpp.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace umbra {

enum class ExrCompression { Zip, Piz, None };

struct ExrPartSource {
    std::string name;
    std::vector<std::string> channels; // the order of the samples `fill` writes (any order)
    std::map<std::string, std::string> attributes; // string attributes of this part's header
    // Rows [y0, y1) of the part: either writes width * (y1 - y0) * channels floats to `out`,
    // interleaved per pixel in `channels` order, and returns nullopt, or returns the one value
    // every sample of those rows has (leaving `out` as it is).
    std::function<std::optional<float>(int y0, int y1, float* out)> fill;
};

// What writing cost: chunks compressed, and chunks written as a copy of a constant chunk
// compressed before.
struct ExrWriteStats {
    uint64_t chunks_encoded = 0;
    uint64_t chunks_copied = 0;
};

// Writes every part (FLOAT samples, identical data and display windows [0, width) x
// [0, height)) to a temporary file in the destination's folder, fsyncs it and renames it into
// place: readers never see a partial file. Parts are written in order, each from its first row
// to its last. Throws std::runtime_error naming the path on failure, leaving no file behind.
ExrWriteStats write_exr_parts(const std::string& path, int width, int height,
                              const std::vector<ExrPartSource>& parts,
                              ExrCompression compression = ExrCompression::Zip);

} // namespace umbra
