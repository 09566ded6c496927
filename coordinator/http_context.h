#pragma once
// What the coordinator's --http port reads (docs/operations.md): the store's views, where
// frames and previews live, the merger's and the services' counters, who may read it. Handed to
// the routes, the dashboard, the metrics page and the access check instead of the Coordinator
// that owns all of them.
#include <atomic>
#include <functional>
#include <string>

#include "coordinator/frame_merger.h"
#include "coordinator/histogram.h"
#include "coordinator/job_store.h"
#include "coordinator/rpc_metrics.h"

namespace umbra::coord {

// Counters the services update and /metrics reports.
struct FarmCounters {
    Histogram tile_seconds; // accepted tiles' render time (the workers' wall clock)
    std::atomic<uint64_t> samples_total{0}, tiles_completed{0};
    std::atomic<uint64_t> auth_refused{0}; // requests refused for their token
};

struct HttpContext {
    JobStore& store;
    FrameMerger& merger;
    RpcCounters& rpc;
    FarmCounters& counters;
    std::string output_root; // frames
    std::string data_dir;    // previews under DATA/previews
    // Access (http_access.h): whether the port needs the client token, the token, and whether
    // /metrics is open anyway.
    bool needs_token = false;
    std::string client_token;
    bool metrics_open = false;
    std::function<bool()> stopping;
    // "busy", "idle" or "lost" (Coordinator::worker_state).
    std::function<const char*(const StoreViews::WorkerInfo&, double now)> worker_state;
};

} // namespace umbra::coord
