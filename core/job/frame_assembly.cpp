#include "core/job/frame_assembly.h"

#include "core/util/log.h"

namespace umbra {

FrameBuffer make_frame_buffer(const Scene& scene) {
    return FrameBuffer(scene.camera.width, scene.camera.height, scene.layer_layout.channels(),
                       scene.layer_layout.num_layers());
}

ResolvedFrame write_assembled_frame(const std::string& path, const Scene& scene,
                                    const FrameBuffer& fb, double seconds,
                                    const std::map<std::string, std::string>& extra) {
    ResolvedFrame img = fb.resolve_sparse(frame_channel_names(scene));
    if (const uint64_t bad = fb.stats().invalid_samples) {
        const auto [x, y] = fb.first_dropped_pixel();
        log_warning(strprintf("frame %d: %llu samples were NaN or infinite and were dropped "
                              "(first at pixel %d,%d); %s",
                              scene.frame, (unsigned long long)bad, x, y, path.c_str()));
    }
    FrameMetadata meta;
    meta.render_seconds = seconds;
    meta.stats = fb.stats();
    meta.extra = extra;
    meta.extra["umbra/frame"] = std::to_string(scene.frame);
    write_frame_exr(path, scene, img, meta);
    return img;
}

} // namespace umbra
