#include "core/render/bootstrap.h"

#include "core/render/frame_output.h"
#include "core/render/render_frame.h"

namespace umbra {

int bootstrap_prune_layers(Scene& scene, int threads) {
    ShadowLayerSettings& sl = scene.shadow_layers;
    if (sl.bootstrap_spp <= 0 || sl.prune_threshold <= 0 || scene.layer_layout.num_layers() == 0)
        return 0;
    const RenderSettings saved = scene.settings;
    scene.settings.spp = sl.bootstrap_spp;
    scene.settings.seed = saved.seed ^ 0xb0075742a9ull; // independent of the full render's samples
    FrameOptions fo;
    fo.threads = threads;
    const ResolvedFrame frame = render_frame(scene, fo).resolve_sparse(frame_channel_names(scene));
    scene.settings = saved;
    const std::vector<int> keep = surviving_layers(scene, frame);
    const LayerLayout& layout = scene.layer_layout;
    int disabled = 0;
    for (int i = 1, k = 0; i <= layout.num_layers(); ++i) {
        if (k < int(keep.size()) && keep[k] == i) {
            ++k;
            continue;
        }
        sl.disabled_layers.push_back(layout.mask(i));
        ++disabled;
    }
    scene.update_layer_layout();
    return disabled;
}

} // namespace umbra
