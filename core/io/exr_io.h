#pragma once
// Multi-part OpenEXR output (docs/exr-layout.md) and input. OpenEXR's headers stay in exr_io.cpp.
#include <map>
#include <memory>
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
// A frame of a thousand layers at 1080p is tens of gigabytes this way: read such files part by
// part with ExrFile.
std::vector<ExrPartData> read_exr(const std::string& path);

struct ExrPartHeader {
    std::string name;
    int width = 0, height = 0;
    std::vector<std::string> channel_names;        // file order (alphabetical)
    std::map<std::string, std::string> attributes; // string attributes only
};

// An EXR open for reading one part at a time: the headers up front, pixels on demand.
class ExrFile {
public:
    explicit ExrFile(const std::string& path); // throws std::runtime_error naming the path
    ~ExrFile();
    ExrFile(const ExrFile&) = delete;
    ExrFile& operator=(const ExrFile&) = delete;
    int parts() const { return int(headers_.size()); }
    const ExrPartHeader& header(int i) const { return headers_[size_t(i)]; }
    int find(const std::string& name) const; // the part's index, or -1
    ExrPartData read(int i) const;           // throws std::runtime_error naming the path

private:
    struct Impl;
    std::string path_;
    std::unique_ptr<Impl> impl_;
    std::vector<ExrPartHeader> headers_;
};

} // namespace umbra
