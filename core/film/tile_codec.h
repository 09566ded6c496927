#pragma once
// A tile result as bytes, for sending over the farm's wire and spooling to disk: a versioned,
// little-endian layout with the sparse layers as they are. decode_tile() validates everything
// (sizes against the byte count before allocating, ranges, ordering) and never trusts the input.
#include <cstdint>
#include <string>
#include <vector>

#include "core/film/tile.h"

namespace umbra {

std::vector<uint8_t> encode_tile(const TileResult& tile);
// Returns false with `error` set ("truncated at byte N", "bad magic", ...) on any problem.
bool decode_tile(const uint8_t* data, size_t size, TileResult* tile, std::string* error);

} // namespace umbra
