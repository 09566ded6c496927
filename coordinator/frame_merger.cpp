#include "coordinator/frame_merger.h"
#include "core/util/log.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "coordinator/job_paths.h"
#include "coordinator/rpc_metrics.h"
#include "core/film/tile_codec.h"
#include "core/io/mapped_file.h"
#include "core/job/frame_assembly.h"
#include "proto/wire/spec_convert.h"

namespace umbra::coord {

FrameMerger::FrameMerger(JobStore& store, BlobFolder blobs, std::string output_root)
    : store_(store), blobs_(std::move(blobs)), output_root_(std::move(output_root)),
      thread_([this] { run(); }) {}

FrameMerger::~FrameMerger() {
    {
        std::lock_guard<std::mutex> l(mu_);
        stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
}

void FrameMerger::enqueue(const std::string& job_id, int frame) {
    {
        std::lock_guard<std::mutex> l(mu_);
        for (const FrameRef& f : queue_)
            if (f.job_id == job_id && f.frame == frame) return;
        queue_.push_back({job_id, frame});
    }
    cv_.notify_all();
}

void FrameMerger::run() {
    for (;;) {
        FrameRef f;
        {
            std::unique_lock<std::mutex> l(mu_);
            cv_.wait(l, [&] { return stop_ || !queue_.empty(); });
            if (stop_) return;
            // Taken off the queue before merging: a frame that becomes ready again meanwhile
            // (an unreadable tile re-rendered) is queued again, not lost to the dedup.
            f = queue_.front();
            queue_.pop_front();
        }
        try {
            merge(f.job_id, f.frame);
        } catch (const std::exception& e) {
            // A frame that cannot be written fails its job with the reason; the spool stays, so
            // nothing finished is lost (`umbra retry` merges it again).
            log_warning(
                strprintf("merging %s frame %d failed: %s", f.job_id.c_str(), f.frame, e.what()));
            store_.transitions.fail_job(f.job_id, "writing frame " + std::to_string(f.frame) +
                                                      " failed: " + e.what());
        }
    }
}

void FrameMerger::merge(const std::string& job_id, int frame) {
    const auto start = std::chrono::steady_clock::now();
    const uint64_t cpu_start = thread_cpu_micros();
    const std::optional<Lease> job = store_.views.job_info(job_id);
    const auto state = store_.views.job_state(job_id);
    // A job cancelled or failed meanwhile is not written (a retry queues its frames again), nor
    // a frame queued twice and already written.
    if (!job || !state || (*state != v1::JOB_QUEUED && *state != v1::JOB_RUNNING)) return;
    if (store_.views.frame_is_written(job_id, frame)) return;
    const JobAssets assets = job_assets(blobs_, *job);
    // The frame's layout only: no asset is parsed in the coordinator (docs/reliability.md).
    std::unique_ptr<Scene> scene =
        load_job_frame(assets.scene_path, wire::from_proto(job->spec), frame,
                       assets.shared ? nullptr : &assets.map, 1, false, job->scene, {}, true);
    // The workers' bootstrap pass decided which layers exist; the tiles carry only those.
    scene->shadow_layers.disabled_layers = store_.views.frame_disabled_layers(job_id, frame);
    scene->update_layer_layout();
    FrameBuffer fb = make_frame_buffer(*scene);
    const auto loaded = std::chrono::steady_clock::now();
    const uint64_t cpu_loaded = thread_cpu_micros();
    const std::vector<StoreViews::SpooledTile> spool = store_.views.frame_spool(job_id, frame);
    uint64_t bytes = 0;
    double render_seconds = 0;
    std::vector<int64_t> unreadable;
    std::string first_error;
    for (const StoreViews::SpooledTile& t : spool) {
        TileResult tile;
        std::string err;
        try {
            const MappedFile data(t.path);
            if (decode_tile(data.data(), data.size(), &tile, &err)) bytes += data.size();
        } catch (const std::exception& e) {
            err = e.what();
        }
        if (!err.empty()) {
            unreadable.push_back(t.task_id);
            if (first_error.empty()) first_error = t.path + ": " + err;
            continue;
        }
        if (unreadable.empty()) fb.merge(tile);
        render_seconds += tile.stats.seconds;
    }
    if (!unreadable.empty()) {
        // Checked when they arrived, so the disk lost them: render those tiles again.
        log_warning(strprintf("job %s frame %d: %zu spooled tile%s unreadable (%s); re-queued",
                              job_id.c_str(), frame, unreadable.size(),
                              unreadable.size() == 1 ? "" : "s", first_error.c_str()));
        store_.transitions.requeue_spooled(job_id, frame, unreadable);
        return;
    }
    const auto added = std::chrono::steady_clock::now();
    const uint64_t cpu_added = thread_cpu_micros();
    const std::string rel = store_.views.frame_output(job_id, frame);
    // Checked again now: a folder on the way may have become a symlink since submission.
    const std::filesystem::path out = path_inside(output_root_, rel, "output");
    std::filesystem::create_directories(out.parent_path());
    write_assembled_frame(out.string(), *scene, fb, render_seconds,
                          {{"umbra/scene", job->scene}, {"umbra/job", job_id}});
    store_.transitions.frame_written(job_id, frame);
    for (const StoreViews::SpooledTile& t : spool) std::remove(t.path.c_str());
    const auto micros = [](auto a, auto b) {
        return uint64_t(std::chrono::duration_cast<std::chrono::microseconds>(b - a).count());
    };
    const auto written = std::chrono::steady_clock::now();
    load_micros += micros(start, loaded);
    add_micros += micros(loaded, added);
    write_micros += micros(added, written);
    load_cpu_micros += cpu_loaded - cpu_start;
    add_cpu_micros += cpu_added - cpu_loaded;
    write_cpu_micros += thread_cpu_micros() - cpu_added;
    frames_merged++;
    tiles_merged += spool.size();
    tile_render_micros += uint64_t(render_seconds * 1e6);
    bytes_merged += bytes;
    merge_micros += uint64_t(std::chrono::duration_cast<std::chrono::microseconds>(
                                 std::chrono::steady_clock::now() - start)
                                 .count());
}

} // namespace umbra::coord
