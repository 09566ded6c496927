#include "core/render/render_tile.h"

#include <bit>
#include <chrono>

#include "core/film/filter.h"
#include "core/integrator/layer_layout.h"
#include "core/integrator/path_tracer.h"

namespace umbra {

TileResult render_tile(const Scene& scene, const TileTask& task) {
    const auto start = std::chrono::steady_clock::now();
    const LayerLayout& layout = scene.layer_layout;
    TileResult result;
    result.task = task;
    result.channels = layout.channels();
    result.sums.assign(size_t(task.width()) * task.height() * result.channels, 0.0);
    const PathTracer tracer(scene);
    const FilterSampler filter(scene.settings.filter, scene.settings.filter_radius);
    RenderStats& stats = result.stats;
    ContributionList contributions;
    const bool scattered = layout.aovs().scattered;
    const int zrp_ch = layout.zero_radiance_channel();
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
                contributions.clear();
                const PathResult r = tracer.trace(ray, sampler, stats, contributions);
                ++stats.samples;
                // Commit the sample only if every contribution is finite: one NaN must not
                // poison a pixel of any layer.
                bool finite = true, any = false;
                for (const LayerContribution& c : contributions) {
                    finite &= is_finite(c.value);
                    any |= !is_black(c.value);
                }
                if (!finite) {
                    ++stats.invalid_samples;
                    continue;
                }
                if (!any) {
                    ++stats.zero_radiance_paths;
                    if (zrp_ch >= 0) px[zrp_ch] += 1;
                }
                for (const LayerContribution& c : contributions) {
                    const int li = layout.index(c.mask);
                    if (li < 0) continue; // a layer beyond max_order
                    double* d = px + LayerLayout::channel(li);
                    d[0] += c.value.x;
                    d[1] += c.value.y;
                    d[2] += c.value.z;
                    if (scattered && c.interacted) {
                        double* g = px + layout.scattered_all_channel();
                        g[0] += c.value.x, g[1] += c.value.y, g[2] += c.value.z;
                        if (c.mask == 0)
                            for (uint32_t m = c.interacted; m; m &= m - 1) {
                                double* e = px + layout.scattered_channel(std::countr_zero(m));
                                e[0] += c.value.x, e[1] += c.value.y, e[2] += c.value.z;
                            }
                    }
                }
                px[3] += r.alpha;
            }
        }
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

} // namespace umbra
