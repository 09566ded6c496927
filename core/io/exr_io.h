#pragma once
// Multi-part OpenEXR output (docs/exr-layout.md) and input. OpenEXR's headers stay in exr_io.cpp.
#include <map>
#include <string>
#include <vector>

#include "core/film/frame_buffer.h"
#include "core/io/exr_writer.h"

namespace umbra {

struct ExrChannel {
    std::string name; // as stored in the file, e.g. "R" or "shadow_smoke.R"
    int source = 0;   // channel index in the part's image
};

struct ExrPart {
    std::string name;
    const Image* image = nullptr;
    std::vector<ExrChannel> channels;
    std::map<std::string, std::string> attributes; // string attributes of this part's header
};

// Writes all parts of dense images (FLOAT pixels, identical data and display windows) through
// write_exr_parts(): a temporary file in the destination folder, fsynced, renamed into place.
// Throws std::runtime_error naming the path on failure, leaving no file behind.
void write_exr(const std::string& path, const std::vector<ExrPart>& parts,
               ExrCompression compression = ExrCompression::Zip);

struct ExrPartData {
    std::string name;
    Image image; // channels in file order (alphabetical, as OpenEXR stores them)
    std::map<std::string, std::string> attributes; // string attributes only
};

// Reads every part of a scanline EXR as float. Throws std::runtime_error naming the path.
std::vector<ExrPartData> read_exr(const std::string& path);

} // namespace umbra
