#include "core/render/render_tile.h"

#include <chrono>

#include "core/film/filter.h"
#include "core/integrator/path_tracer.h"

namespace umbra {

TileResult render_tile(const Scene& scene, const TileTask& task) {
    const auto start = std::chrono::steady_clock::now();
    TileResult result;
    result.task = task;
    result.channels = kMainChannels;
    result.sums.assign(size_t(task.width()) * task.height() * result.channels, 0.0);
    const PathTracer tracer(scene);
    const FilterSampler filter(scene.settings.filter, scene.settings.filter_radius);
    RenderStats& stats = result.stats;
    for (int y = task.y0; y < task.y1; ++y)
        for (int x = task.x0; x < task.x1; ++x) {
            double* px =
                &result
                     .sums[(size_t(y - task.y0) * task.width() + (x - task.x0)) * result.channels];
            for (int s = task.sample_begin; s < task.sample_end; ++s) {
                Sampler sampler({scene.settings.seed, task.frame, x, y, uint32_t(s)});
                const Vec2 off = filter.sample(sampler.get2d());
                const Vec2 lens = sampler.get2d();
                const Ray ray = scene.camera.generate_ray(float(x) + 0.5f + off.x,
                                                          float(y) + 0.5f + off.y, lens);
                const PathResult r = tracer.trace(ray, sampler, stats);
                ++stats.samples;
                if (!is_finite(r.radiance)) {
                    ++stats.invalid_samples;
                    continue;
                }
                if (is_black(r.radiance)) ++stats.zero_radiance_paths;
                px[0] += r.radiance.x;
                px[1] += r.radiance.y;
                px[2] += r.radiance.z;
                px[3] += r.alpha;
            }
        }
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

} // namespace umbra
