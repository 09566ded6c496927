// /metrics in the Prometheus text format. Every family is prefixed umbra_; docs/operations.md
// says what each means.
#include <sstream>

#include "coordinator/http_context.h"
#include "coordinator/http_routes.h"
#include "coordinator/job_store.h"
#include "proto/wire/spec_convert.h"

namespace umbra::coord {
namespace {

void family(std::ostream& m, const char* name, const char* type, const char* help) {
    m << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n";
}

} // namespace

std::string metrics_text(HttpContext& c) {
    std::ostringstream m;
    JobStore& store = c.store;
    family(m, "umbra_build_info", "gauge", "Version of this coordinator.");
    m << "umbra_build_info{version=\"" << UMBRA_VERSION << "\"} 1\n";

    const StoreViews::TaskCounts t = store.views.task_counts();
    family(m, "umbra_queue_depth", "gauge", "Tasks waiting for a worker, of jobs that can run.");
    m << "umbra_queue_depth " << t.queue_depth << "\n";
    family(m, "umbra_tasks", "gauge", "Tile tasks by state (all jobs in the store).");
    m << "umbra_tasks{state=\"queued\"} " << t.queued << "\n"
      << "umbra_tasks{state=\"leased\"} " << t.leased << "\n"
      << "umbra_tasks{state=\"done\"} " << t.done << "\n"
      << "umbra_tasks{state=\"dropped\"} " << t.dropped << "\n";

    std::map<std::string, int64_t> jobs;
    for (v1::JobState st :
         {v1::JOB_QUEUED, v1::JOB_RUNNING, v1::JOB_DONE, v1::JOB_FAILED, v1::JOB_CANCELLED})
        jobs[wire::job_state_name(st)] = 0;
    for (const auto& [st, n] : store.views.job_counts()) jobs[wire::job_state_name(st)] += n;
    family(m, "umbra_jobs", "gauge", "Jobs by state.");
    for (const auto& [name, n] : jobs) m << "umbra_jobs{state=\"" << name << "\"} " << n << "\n";

    const double now = unix_now();
    std::map<std::string, int> workers = {{"busy", 0}, {"idle", 0}, {"lost", 0}};
    for (const StoreViews::WorkerInfo& w : store.views.workers()) workers[c.worker_state(w, now)]++;
    family(m, "umbra_workers", "gauge", "Registered workers by state.");
    for (const auto& [name, n] : workers)
        m << "umbra_workers{state=\"" << name << "\"} " << n << "\n";

    c.counters.tile_seconds.write(m, "umbra_tile_render_seconds",
                                  "Workers' wall-clock render time of accepted tiles.");
    family(m, "umbra_samples_total", "counter",
           "Samples rendered in accepted tiles (rate() gives samples/s).");
    m << "umbra_samples_total " << c.counters.samples_total << "\n";
    family(m, "umbra_tiles_completed_total", "counter", "Tile results accepted.");
    m << "umbra_tiles_completed_total " << c.counters.tiles_completed << "\n";

    FrameMerger& mg = c.merger;
    family(m, "umbra_frames_merged_total", "counter", "Frames merged and written.");
    m << "umbra_frames_merged_total " << mg.frames_merged << "\n";
    family(m, "umbra_tiles_merged_total", "counter", "Spooled tiles added into frames.");
    m << "umbra_tiles_merged_total " << mg.tiles_merged << "\n";
    family(m, "umbra_merge_bytes_total", "counter", "Bytes of spooled tiles merged.");
    m << "umbra_merge_bytes_total " << mg.bytes_merged << "\n";
    family(m, "umbra_merge_seconds_total", "counter", "Wall time spent merging frames.");
    m << "umbra_merge_seconds_total " << double(mg.merge_micros) * 1e-6 << "\n";
    family(m, "umbra_tile_render_seconds_total", "counter",
           "Workers' render time of the tiles merged.");
    m << "umbra_tile_render_seconds_total " << double(mg.tile_render_micros) * 1e-6 << "\n";
    family(m, "umbra_merge_phase_seconds_total", "counter",
           "Merge wall time by phase: building the frame's scene, adding tiles, writing the EXR.");
    m << "umbra_merge_phase_seconds_total{phase=\"scene\"} " << double(mg.load_micros) * 1e-6
      << "\n"
      << "umbra_merge_phase_seconds_total{phase=\"tiles\"} " << double(mg.add_micros) * 1e-6 << "\n"
      << "umbra_merge_phase_seconds_total{phase=\"exr\"} " << double(mg.write_micros) * 1e-6
      << "\n";
    family(m, "umbra_merge_phase_cpu_seconds_total", "counter", "Merge CPU time by phase.");
    m << "umbra_merge_phase_cpu_seconds_total{phase=\"scene\"} "
      << double(mg.load_cpu_micros) * 1e-6 << "\n"
      << "umbra_merge_phase_cpu_seconds_total{phase=\"tiles\"} " << double(mg.add_cpu_micros) * 1e-6
      << "\n"
      << "umbra_merge_phase_cpu_seconds_total{phase=\"exr\"} " << double(mg.write_cpu_micros) * 1e-6
      << "\n";

    RpcCounters& rpc = c.rpc;
    family(m, "umbra_rpc_seconds_total", "counter", "Wall time in RPC handlers.");
    for (size_t i = 0; i < rpc.size(); ++i)
        m << "umbra_rpc_seconds_total{rpc=\"" << rpc_name(Rpc(i)) << "\"} "
          << double(rpc[i].micros) * 1e-6 << "\n";
    family(m, "umbra_rpc_cpu_seconds_total", "counter", "CPU time in RPC handlers.");
    for (size_t i = 0; i < rpc.size(); ++i)
        m << "umbra_rpc_cpu_seconds_total{rpc=\"" << rpc_name(Rpc(i)) << "\"} "
          << double(rpc[i].cpu_micros) * 1e-6 << "\n";
    family(m, "umbra_rpc_calls_total", "counter", "RPC calls handled.");
    for (size_t i = 0; i < rpc.size(); ++i)
        m << "umbra_rpc_calls_total{rpc=\"" << rpc_name(Rpc(i)) << "\"} " << rpc[i].calls << "\n";
    family(m, "umbra_auth_refused_total", "counter", "Calls refused for a missing or wrong token.");
    m << "umbra_auth_refused_total " << c.counters.auth_refused << "\n";
    return m.str();
}

} // namespace umbra::coord
