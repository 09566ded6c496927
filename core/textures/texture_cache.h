#pragma once
// Image textures through OpenImageIO's TextureSystem: PNG, JPEG, TIFF, EXR, .tx and whatever
// else OIIO reads, mip-mapped (in memory when the file is not: "automip"), tiled and cached
// under one memory bound for the whole process (render.texture_cache_mb), so a sequence's
// frames and a worker's tasks share what is loaded. OIIO's headers stay in the .cpp.
#include <cstddef>
#include <string>

namespace umbra {

struct TextureInfo {
    int width = 0, height = 0, channels = 0;
    bool is_float = false; // half/float/double pixels (linear by default); else integer
};

class TextureCache {
public:
    // The process's one cache.
    static TextureCache& instance();
    // The bound on the pixels held in memory (OIIO's max_memory_MB); the last scene loaded sets
    // it.
    void set_memory_limit_mb(double mb);
    // The largest file without mip levels that open() accepts, in pixels (8192 x 8192 unless
    // set); such a file is read whole, at most four channels' worth of this many pixels. The
    // fuzzer lowers it, as a worker with little memory would.
    void set_unmipped_pixel_limit(long long pixels);
    // Opens `path` (its header only: pixels are read on demand) and returns a handle for
    // lookup(). Throws std::runtime_error with OIIO's message if the file cannot be read as an
    // image. Thread-safe.
    const void* open(const std::string& path, TextureInfo* info);
    // A filtered lookup at (s, t) (s to the right, t downwards from the top row: OIIO's texture
    // space, both wrapping periodically) over a footprint `width` wide in the same units;
    // `n` channels from `first` (missing channels read 0, a grey image gives its one channel to
    // every colour). Returns false (and fills 0) if the pixels cannot be read.
    bool lookup(const void* handle, float s, float t, float width, int first, int n,
                float* out) const;
    // Drops what is cached of `path` (the file changed on disk); its handles stay valid.
    void invalidate(const std::string& path);
    // Bytes of pixels held now, and the peak (for the benchmarks).
    size_t memory_bytes() const;

private:
    TextureCache();
    ~TextureCache();
    struct Impl;
    Impl* impl_;
};

} // namespace umbra
