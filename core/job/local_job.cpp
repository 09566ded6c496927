#include "core/job/local_job.h"

#include <chrono>
#include <mutex>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/job/frame_assembly.h"
#include "core/render/bootstrap.h"
#include "core/render/render_tile.h"

namespace umbra {

void run_local_job(const std::string& scene_path, const JobSpec& spec, int threads,
                   const LocalJobHooks& hooks, std::unique_ptr<Scene> first) {
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    for (const int frame : spec.frames()) {
        const auto start = std::chrono::steady_clock::now();
        std::unique_ptr<Scene> scene;
        if (first && first->frame == frame) {
            scene = std::move(first);
            bootstrap_prune_layers(*scene, threads);
        } else {
            scene = load_job_frame(scene_path, spec, frame, nullptr, threads);
        }
        if (hooks.on_frame_start) hooks.on_frame_start(*scene);
        const std::vector<TileTask> tasks = job_frame_tasks(*scene, spec);
        // Results are kept until the frame is done and merged in task order, exactly as the
        // coordinator merges its spool.
        std::vector<TileResult> results(tasks.size());
        std::mutex mu;
        size_t done = 0;
        arena.execute([&] {
            tbb::parallel_for(
                size_t(0), tasks.size(),
                [&](size_t i) {
                    results[i] = render_tile(*scene, tasks[i]);
                    std::lock_guard<std::mutex> lock(mu);
                    ++done;
                    if (hooks.on_progress) hooks.on_progress(done, tasks.size());
                },
                tbb::simple_partitioner());
        });
        FrameBuffer fb = make_frame_buffer(*scene);
        for (TileResult& r : results) {
            fb.merge(r);
            r = TileResult(); // the frame buffer holds what it needs
        }
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const std::string path = frame_output_path(spec.output, frame);
        const ResolvedFrame img =
            write_assembled_frame(path, *scene, fb, secs, {{"umbra/scene", scene_path}});
        if (hooks.on_frame_done) hooks.on_frame_done(*scene, path, img, fb.stats(), secs);
    }
}

} // namespace umbra
