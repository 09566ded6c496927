#pragma once
#include <string>

#include "core/film/frame_buffer.h"

namespace umbra {

// Writes an 8-bit sRGB preview of channels r, g, b (linear, scaled by 2^exposure and clipped).
// Throws std::runtime_error naming the path on failure. Written to a temporary name and renamed.
void write_png_preview(const std::string& path, const Image& image, int r = 0, int g = 1, int b = 2,
                       float exposure = 0);

} // namespace umbra
