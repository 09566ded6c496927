// libFuzzer: arbitrary bytes as an image texture, through TextureCache (OpenImageIO's readers:
// PNG, JPEG, TIFF, EXR chosen by the first byte, the file's name being what OIIO goes by) and
// a few filtered lookups at every mip level. Every input ends in pixels or an error message.
#include <exception>
#include <new>

#include "core/textures/texture_cache.h"
#include "tests/fuzz/asset_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1 || size > (1 << 16)) return 0;
    static const char* kExtensions[] = {"png", "jpg", "tif", "exr"};
    const std::string path = umbra::fuzz::write_input(data + 1, size - 1, kExtensions[data[0] % 4]);
    umbra::TextureCache& cache = umbra::TextureCache::instance();
    // As a small worker would: 32 MB of cache, unmipped files up to 256 x 256. Larger ones are
    // slow here, not in a render: a damaged header claiming 12000 x 1200 pixels costs seconds
    // of decoding under ASan, and a 6 x 25349 TIFF 44 s (31 ms without ASan, whose bookkeeping
    // of OIIO's per-call scanline buffers is what takes the time).
    static const bool bounded =
        (cache.set_memory_limit_mb(32), cache.set_unmipped_pixel_limit(256 * 256), true);
    (void)bounded;
    cache.invalidate(path); // the same name held the previous input
    try {
        umbra::TextureInfo info;
        const void* h = cache.open(path, &info);
        float px[4];
        for (float width : {0.0f, 0.01f, 0.3f, 2.0f})
            cache.lookup(h, 0.37f, 0.61f, width, 0, 4, px);
    } catch (const std::bad_alloc&) {
    } catch (const std::exception&) {
    }
    return 0;
}
