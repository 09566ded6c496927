#include "core/render/render_frame.h"

#include <mutex>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/render/render_tile.h"

namespace umbra {

FrameBuffer render_frame(const Scene& scene, const FrameOptions& options) {
    const Camera& cam = scene.camera;
    const std::vector<TileTask> tasks =
        make_tile_tasks(scene.frame, cam.crop_x0, cam.crop_y0, cam.crop_x1, cam.crop_y1,
                        std::max(1, options.tile_size), scene.settings.spp);
    FrameBuffer fb(cam.width, cam.height, scene.layer_layout.channels(),
                   scene.layer_layout.num_layers());
    std::mutex mu;
    size_t done = 0;
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(
            size_t(0), tasks.size(),
            [&](size_t i) {
                TileResult r = render_tile(scene, tasks[i]);
                std::lock_guard<std::mutex> lock(mu);
                fb.merge(r);
                ++done;
                if (options.on_progress) options.on_progress(done, tasks.size());
            },
            tbb::simple_partitioner());
    });
    return fb;
}

} // namespace umbra
