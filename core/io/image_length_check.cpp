#include "core/io/image_length_check.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <stdexcept>

#include "core/util/bounded_text.h"

namespace umbra {

namespace {

constexpr uint32_t kExrMagic = 20000630; // 76 2f 31 01, little-endian
constexpr uint32_t kExrMultipartFlag = 0x1000, kExrLongNamesFlag = 0x400;
constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

class Walk {
public:
    Walk(const std::string& path, std::ifstream& in, uint64_t size, const char* format)
        : path_(path), in_(in), size_(size), format_(format) {}

    uint64_t remaining() const { return size_ - pos_; }

    // A NUL-terminated name of at most `max` characters; empty means the end of a header.
    // OpenEXR reads no further than that either: a longer name would be parsed differently by
    // the library than here, so it is refused.
    std::string name(const char* what, size_t max) {
        std::string s;
        for (;;) {
            if (remaining() == 0) fail(std::string("the file ends inside ") + what);
            const int c = in_.get();
            ++pos_;
            if (c == 0) return s;
            if (s.size() >= max)
                fail(std::string(what) + " '" + bound_text(s, 40) + "...' is over " +
                     std::to_string(max) + " characters");
            s.push_back(char(c));
        }
    }

    void bytes(unsigned char* b, size_t n, const char* what) {
        if (remaining() < n) fail(std::string("the file ends inside ") + what);
        in_.read(reinterpret_cast<char*>(b), std::streamsize(n));
        pos_ += n;
    }

    uint32_t u32_le(const char* what) {
        unsigned char b[4];
        bytes(b, 4, what);
        return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
    }

    uint32_t u32_be(const char* what) {
        unsigned char b[4];
        bytes(b, 4, what);
        return uint32_t(b[3]) | uint32_t(b[2]) << 8 | uint32_t(b[1]) << 16 | uint32_t(b[0]) << 24;
    }

    int peek() { return remaining() ? in_.peek() : -1; }

    void skip(uint64_t n) {
        in_.seekg(std::streamoff(n), std::ios::cur);
        pos_ += n;
    }

    [[noreturn]] void fail(const std::string& problem) const {
        throw std::runtime_error(path_ + ": damaged " + format_ + " file: " + problem);
    }

private:
    const std::string& path_;
    std::ifstream& in_;
    uint64_t size_, pos_ = 0;
    const char* format_;
};

// The sizes of OpenEXR's fixed-size attribute types. The library reads that many bytes whatever
// the length field says, so a length that disagrees would make it parse the rest of the header
// differently from this walk.
size_t exr_fixed_size(const std::string& type) {
    static const std::pair<const char*, size_t> kSizes[] = {{"box2i", 16},
                                                            {"box2f", 16},
                                                            {"v2i", 8},
                                                            {"v2f", 8},
                                                            {"v2d", 16},
                                                            {"v3i", 12},
                                                            {"v3f", 12},
                                                            {"v3d", 24},
                                                            {"int", 4},
                                                            {"float", 4},
                                                            {"double", 8},
                                                            {"compression", 1},
                                                            {"lineOrder", 1},
                                                            {"envmap", 1},
                                                            {"deepImageState", 1},
                                                            {"chromaticities", 32},
                                                            {"m33f", 36},
                                                            {"m33d", 72},
                                                            {"m44f", 64},
                                                            {"m44d", 128},
                                                            {"rational", 8},
                                                            {"tiledesc", 9},
                                                            {"timecode", 8},
                                                            {"keycode", 28}};
    for (const auto& [name, size] : kSizes)
        if (type == name) return size;
    return 0;
}

// After the magic number: the version, then each part's header, a list of attributes
// (name NUL type NUL length value) ended by an empty name.
void walk_exr(Walk& walk) {
    const uint32_t version = walk.u32_le("the version field");
    const bool multipart = (version & kExrMultipartFlag) != 0;
    const size_t max_name = (version & kExrLongNamesFlag) ? 255 : 31;
    for (int header = 0;; ++header) {
        for (;;) {
            const std::string attribute = walk.name("an attribute's name", max_name);
            if (attribute.empty()) break;
            const std::string type = walk.name("an attribute's type", max_name);
            const uint32_t bytes = walk.u32_le("an attribute's length");
            if (bytes > walk.remaining())
                walk.fail("header attribute '" + bound_text(attribute, 40) + "' (" +
                          bound_text(type, 40) + ") of part " + std::to_string(header) +
                          " claims " + std::to_string(bytes) + " bytes; " +
                          std::to_string(walk.remaining()) + " are left in the file");
            const size_t fixed = exr_fixed_size(type);
            if (fixed && bytes != fixed)
                walk.fail("header attribute '" + bound_text(attribute, 40) + "' (" + type +
                          ") of part " + std::to_string(header) + " has " + std::to_string(bytes) +
                          " bytes; the type has " + std::to_string(fixed));
            walk.skip(bytes);
        }
        // A multi-part file lists its headers one after another and ends the list with an
        // empty one; a single-part file has exactly one.
        if (!multipart || walk.peek() == 0) return;
        if (walk.peek() < 0) walk.fail("the file ends inside the list of part headers");
    }
}

// After the signature: chunks of length (big-endian), type, data and CRC, up to IEND. What
// follows IEND, or a file cut short after whole chunks, is libpng's to report.
void walk_png(Walk& walk) {
    for (;;) {
        if (walk.remaining() < 8) return;
        const uint32_t length = walk.u32_be("a chunk's length");
        unsigned char type[4];
        walk.bytes(type, 4, "a chunk's type");
        std::string name;
        for (unsigned char c : type)
            name += (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ? char(c) : '?';
        if (length > 0x7fffffffu || uint64_t(length) + 4 > walk.remaining())
            walk.fail("chunk '" + name + "' claims " + std::to_string(length) + " bytes; " +
                      std::to_string(walk.remaining()) + " are left in the file");
        if (name == "IEND") return;
        walk.skip(uint64_t(length) + 4);
    }
}

} // namespace

void check_image_lengths(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return; // the reader reports a missing or unreadable file in its own words
    in.seekg(0, std::ios::end);
    const auto end = in.tellg();
    if (end < 8) return;
    in.seekg(0);
    unsigned char magic[8];
    in.read(reinterpret_cast<char*>(magic), 8);
    in.seekg(0);
    const uint32_t exr = uint32_t(magic[0]) | uint32_t(magic[1]) << 8 | uint32_t(magic[2]) << 16 |
                         uint32_t(magic[3]) << 24;
    if (exr == kExrMagic) {
        Walk walk(path, in, uint64_t(end), "OpenEXR");
        walk.skip(4);
        walk_exr(walk);
    } else if (std::equal(magic, magic + 8, kPngSignature)) {
        Walk walk(path, in, uint64_t(end), "PNG");
        walk.skip(8);
        walk_png(walk);
    }
}

} // namespace umbra
