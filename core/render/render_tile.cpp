#include "core/render/render_tile.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/film/filter.h"
#include "core/film/layer_layout.h"
#include "core/integrator/path_tracer.h"

namespace umbra {

TileResult render_tile(const Scene& scene, const TileTask& task) {
    if (task.frame != scene.frame)
        throw std::invalid_argument("tile task of frame " + std::to_string(task.frame) +
                                    " given a scene built for frame " +
                                    std::to_string(scene.frame));
    const auto start = std::chrono::steady_clock::now();
    const LayerLayout& layout = scene.layer_layout;
    TileResult result;
    result.task = task;
    result.channels = layout.channels();
    result.num_layers = layout.num_layers();
    const int base = result.channels - 3 * result.num_layers; // main RGBA + AOVs
    result.base_channels = base;
    const size_t px_count = size_t(task.width()) * task.height();
    result.sums.assign(px_count * base, 0.0);
    result.layer_begin.reserve(px_count + 1);
    // One pixel's layer sums, dense while the pixel is rendered; only touched slots are emitted
    // and cleared, so the cost follows the layers a pixel meets, not 2^N.
    std::vector<double> layer_px(size_t(3) * (result.num_layers + 1), 0.0);
    std::vector<uint32_t> touched;
    const PathTracer tracer(scene);
    const FilterSampler filter(scene.settings.filter, scene.settings.filter_radius);
    RenderStats& stats = result.stats;
    ContributionList contributions;
    const bool scattered = layout.aovs().scattered;
    const int zrp_ch = layout.zero_radiance_channel();
    for (int y = task.y0; y < task.y1; ++y)
        for (int x = task.x0; x < task.x1; ++x) {
            double* px = &result.sums[(size_t(y - task.y0) * task.width() + (x - task.x0)) * base];
            // AOV channel c of the frame is base channel c - 3 * layers of the tile.
            const int aov_shift = 3 * result.num_layers;
            uint32_t dropped = 0;
            for (int s = task.sample_begin; s < task.sample_end; ++s) {
                Sampler sampler({scene.settings.seed, task.frame, x, y, uint32_t(s),
                                 uint32_t(scene.settings.sobol_dimensions)});
                const Vec2 off = filter.sample(sampler.get2d());
                const Vec2 lens = sampler.get2d();
                // The shutter position is drawn only when the shutter is open: an instant renders
                // exactly what it rendered before shutters existed.
                const float time = scene.settings.shutter.is_open() ? sampler.time1d() : 0.0f;
                const Ray ray = scene.camera.generate_ray(float(x) + 0.5f + off.x,
                                                          float(y) + 0.5f + off.y, lens, time);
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
                    ++dropped;
                    continue;
                }
                if (!any) {
                    ++stats.zero_radiance_paths;
                    if (zrp_ch >= 0) px[zrp_ch - aov_shift] += 1;
                }
                for (const LayerContribution& c : contributions) {
                    const int li = layout.index(c.mask, c.split);
                    if (li < 0) continue; // a layer beyond max_order
                    double* d = px;
                    if (li > 0) {
                        d = &layer_px[3 * li];
                        if (d[0] == 0 && d[1] == 0 && d[2] == 0) {
                            if (std::find(touched.begin(), touched.end(), uint32_t(li)) ==
                                touched.end())
                                touched.push_back(uint32_t(li));
                        }
                    }
                    d[0] += c.value.x;
                    d[1] += c.value.y;
                    d[2] += c.value.z;
                    if (scattered && c.interacted) {
                        double* g = px + (layout.scattered_all_channel() - aov_shift);
                        g[0] += c.value.x, g[1] += c.value.y, g[2] += c.value.z;
                        if (c.mask == 0)
                            for (uint32_t m = c.interacted; m; m &= m - 1) {
                                double* e = px + (layout.scattered_channel(std::countr_zero(m)) -
                                                  aov_shift);
                                e[0] += c.value.x, e[1] += c.value.y, e[2] += c.value.z;
                            }
                    }
                }
                px[3] += r.alpha;
            }
            if (dropped)
                result.dropped.push_back(
                    {uint32_t(size_t(y - task.y0) * task.width() + (x - task.x0)), dropped});
            // Emit the pixel's layers in layer order (deterministic output) and clear them.
            result.layer_begin.push_back(uint32_t(result.layers.size()));
            std::sort(touched.begin(), touched.end());
            for (uint32_t li : touched) {
                double* d = &layer_px[3 * li];
                result.layers.push_back({li, {d[0], d[1], d[2]}});
                d[0] = d[1] = d[2] = 0;
            }
            touched.clear();
        }
    result.layer_begin.push_back(uint32_t(result.layers.size()));
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

TileResult render_tile_parallel(const Scene& scene, const TileTask& task, int threads,
                                const std::function<bool()>& cancelled) {
    const auto start = std::chrono::steady_clock::now();
    const int rows = task.height();
    std::vector<TileResult> bands(size_t(std::max(rows, 0)));
    std::atomic<bool> stopped{false};
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(
            0, rows,
            [&](int r) {
                if (stopped || (cancelled && cancelled())) {
                    stopped = true;
                    return;
                }
                TileTask band = task;
                band.y0 = task.y0 + r, band.y1 = band.y0 + 1;
                bands[size_t(r)] = render_tile(scene, band);
            },
            tbb::simple_partitioner());
    });
    if (stopped) throw RenderCancelled();
    if (rows <= 0) return render_tile(scene, task);
    // Stitch the bands: pixels are row-major, so rows concatenate.
    TileResult out;
    out.task = task;
    out.channels = bands[0].channels;
    out.num_layers = bands[0].num_layers;
    out.base_channels = bands[0].base_channels;
    size_t sums = 0, layers = 0;
    for (const TileResult& b : bands) sums += b.sums.size(), layers += b.layers.size();
    out.sums.reserve(sums);
    out.layers.reserve(layers);
    out.layer_begin.reserve(size_t(task.width()) * rows + 1);
    for (const TileResult& b : bands) {
        const uint32_t offset = uint32_t(out.layers.size());
        const uint32_t first_pixel = uint32_t(out.layer_begin.size());
        for (const DroppedSamples& d : b.dropped)
            out.dropped.push_back({d.pixel + first_pixel, d.count});
        out.sums.insert(out.sums.end(), b.sums.begin(), b.sums.end());
        for (size_t p = 0; p + 1 < b.layer_begin.size(); ++p)
            out.layer_begin.push_back(b.layer_begin[p] + offset);
        out.layers.insert(out.layers.end(), b.layers.begin(), b.layers.end());
        out.stats.add(b.stats);
    }
    out.layer_begin.push_back(uint32_t(out.layers.size()));
    out.stats.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

} // namespace umbra
