#include "core/job/frame_assembly.h"

namespace umbra {

FrameBuffer make_frame_buffer(const Scene& scene) {
    return FrameBuffer(scene.camera.width, scene.camera.height, scene.layer_layout.channels(),
                       scene.layer_layout.num_layers());
}

Image write_assembled_frame(const std::string& path, const Scene& scene, const FrameBuffer& fb,
                            double seconds, const std::map<std::string, std::string>& extra) {
    Image img = fb.resolve(frame_channel_names(scene));
    FrameMetadata meta;
    meta.render_seconds = seconds;
    meta.stats = fb.stats();
    meta.extra = extra;
    meta.extra["umbra/frame"] = std::to_string(scene.frame);
    write_frame_exr(path, scene, img, meta);
    return img;
}

} // namespace umbra
