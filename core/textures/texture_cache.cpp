#include "core/textures/texture_cache.h"

#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>
#include <algorithm>
#include <mutex>
#include <stdexcept>

#include "core/io/image_length_check.h"
#include "core/util/bounded_text.h"

namespace umbra {

struct TextureCache::Impl {
    OIIO::ImageCache* ic = nullptr;
    OIIO::TextureSystem* ts = nullptr;
    std::mutex mu; // open(): handles are created once per file
    long long unmipped_pixel_limit = 8192LL * 8192;
};

TextureCache& TextureCache::instance() {
    // Never destroyed: at exit, OIIO's own statics may already be gone, and its
    // TextureSystem::destroy deletes with the base class's size (ASan's new-delete-type-mismatch,
    // found by fuzz_texture). The process's end frees the memory.
    static TextureCache* cache = new TextureCache;
    return *cache;
}

TextureCache::TextureCache() : impl_(new Impl) {
    // A private system: the process's texture memory is Umbra's to bound, and nothing else in
    // the process (OpenVDB, OpenEXR) shares OIIO's cache.
    impl_->ic = OIIO::ImageCache::create(false);
    impl_->ts = OIIO::TextureSystem::create(false, impl_->ic);
    impl_->ts->attribute("gray_to_rgb", 1); // a grey image answers every colour channel
    // Colours as painted: a PNG's straight alpha is not multiplied into its colour.
    impl_->ic->attribute("unassociatedalpha", 1);
    impl_->ts->attribute("automip", 1);   // unmipped files get their mip levels in memory
    impl_->ts->attribute("autotile", 64); // and are read in tiles
    impl_->ts->attribute("accept_untiled", 1);
    impl_->ts->attribute("accept_unmipped", 1);
    impl_->ts->attribute("max_memory_MB", 1024.0f);
    impl_->ts->attribute("max_open_files", 100);
}

TextureCache::~TextureCache() {
    OIIO::TextureSystem::destroy(impl_->ts);
    OIIO::ImageCache::destroy(impl_->ic, true);
    delete impl_;
}

void TextureCache::set_unmipped_pixel_limit(long long pixels) {
    std::lock_guard<std::mutex> l(impl_->mu);
    impl_->unmipped_pixel_limit = pixels;
}

void TextureCache::set_memory_limit_mb(double mb) {
    impl_->ts->attribute("max_memory_MB", float(mb));
}

const void* TextureCache::open(const std::string& path, TextureInfo* info) {
    std::lock_guard<std::mutex> l(impl_->mu);
    check_image_lengths(path); // OIIO picks its reader by content too: checked whatever the name
    OIIO::TextureSystem::TextureHandle* h = impl_->ts->get_texture_handle(OIIO::ustring(path));
    OIIO::ImageSpec spec;
    if (!h || !impl_->ts->get_imagespec(h, nullptr, 0, spec)) {
        std::string err = impl_->ts->geterror();
        // OIIO names the file itself; keep its first line and a bounded length.
        if (const size_t nl = err.find('\n'); nl != std::string::npos) err.resize(nl);
        throw std::runtime_error(path + ": cannot read as an image: " +
                                 bound_text(err.empty() ? "unknown error" : err, 300));
    }
    // A file without mip levels is read whole to build them in memory (automip): its size is
    // bounded as an environment image's is; larger textures go through `maketx` (tiled,
    // mip-mapped .tx), whose tiles are read on demand. A damaged header can claim any size.
    // The TextureSystem counts the levels it would build itself (automip), so whether the file
    // has its own comes from the file: a second header-only open, once per texture.
    bool file_has_mip_levels = false;
    if (auto in = OIIO::ImageInput::open(path)) {
        OIIO::ImageSpec level1;
        file_has_mip_levels = in->seek_subimage(0, 1, level1);
        in->close();
    } else {
        OIIO::geterror(); // cleared: the cache could read it, so the limit below applies
    }
    // The texture spans the display (full) window, which OIIO fills around the data window.
    const int fw = std::max(spec.width, spec.full_width),
              fh = std::max(spec.height, spec.full_height);
    const long long pixels = (long long)fw * fh;
    if (spec.width <= 0 || spec.height <= 0 || fw > 65536 || fh > 65536 || spec.nchannels <= 0 ||
        spec.nchannels > 64)
        throw std::runtime_error(
            path + ": the image is " + std::to_string(fw) + " x " + std::to_string(fh) + " with " +
            std::to_string(spec.nchannels) +
            " channels; textures are limited to 65536 x 65536 and 64 channels");
    // Four channels at the pixel limit: 8192 x 8192 RGBA floats are 1 GiB, read whole.
    const long long limit = impl_->unmipped_pixel_limit;
    if (!file_has_mip_levels && (pixels > limit || pixels * spec.nchannels > 4 * limit)) {
        std::string m = path;
        m += ": the image is " + std::to_string(fw) + " x " + std::to_string(fh) + " with " +
             std::to_string(spec.nchannels) + " channels and no mip levels (limit " +
             std::to_string(limit) + " pixels of up to 4 channels for those); convert it " +
             "with `maketx` to a tiled, mip-mapped .tx";
        throw std::runtime_error(m);
    }
    if (info) {
        info->width = spec.width;
        info->height = spec.height;
        info->channels = spec.nchannels;
        info->is_float = spec.format.is_floating_point();
    }
    return h;
}

bool TextureCache::lookup(const void* handle, float s, float t, float width, int first, int n,
                          float* out) const {
    OIIO::TextureOpt opt;
    opt.swrap = opt.twrap = OIIO::TextureOpt::WrapPeriodic;
    opt.firstchannel = first;
    opt.fill = 0;
    // Trilinear between the two mip levels the footprint falls between.
    opt.mipmode = OIIO::TextureOpt::MipModeTrilinear;
    opt.interpmode = OIIO::TextureOpt::InterpBilinear;
    auto* h = static_cast<OIIO::TextureSystem::TextureHandle*>(const_cast<void*>(handle));
    OIIO::TextureSystem::Perthread* thread = impl_->ts->get_perthread_info();
    const bool ok = impl_->ts->texture(h, thread, opt, s, t, width, 0, 0, width, n, out);
    if (!ok) {
        impl_->ts->geterror(); // clear it; the caller reports a failed lookup once
        for (int i = 0; i < n; ++i) out[i] = 0;
    }
    return ok;
}

void TextureCache::invalidate(const std::string& path) {
    impl_->ts->invalidate(OIIO::ustring(path), true);
}

size_t TextureCache::memory_bytes() const {
    long long bytes = 0;
    impl_->ic->getattribute("stat:cache_memory_used", OIIO::TypeInt64, &bytes);
    return size_t(bytes);
}

} // namespace umbra
