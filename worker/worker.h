#pragma once
// umbra-worker's loop: register, lease a task, make sure its assets are local, build (or reuse)
// the frame's scene, render the tile with all threads while a heartbeat keeps the lease, stream
// the result back; on SIGTERM, return the lease and leave.
#include <atomic>
#include <cstdint>
#include <string>

namespace umbra::worker {

struct WorkerOptions {
    std::string coordinator = "127.0.0.1:7878";
    std::string token_file;                                 // the coordinator's worker token
    std::string tls_ca, tls_cert, tls_key, tls_server_name; // TLS; cert + key for mutual TLS
    int threads = 0;                                        // 0: all cores
    std::string cache_dir = "umbra-cache";
    uint64_t cache_bytes = uint64_t(20) << 30;
    std::string name;
    // HOST:PORT for a gRPC health service (grpc.health.v1) that probes can ask: SERVING once
    // registered with the coordinator, NOT_SERVING while leaving. Empty: none.
    std::string health;
    double lease_wait_seconds = 5;   // long poll: how long the coordinator may hold a lease call
    double idle_poll_seconds = 0.25; // wait after a failed lease call; backs off to 2 s
    int max_tasks = 0;               // 0: run until stopped (tests and benchmarks set it)
    // Exit (status 0) after this long without a task: a batch allocation (Slurm) ends when the
    // queue is empty instead of holding its nodes. 0: never.
    double idle_exit_seconds = 0;
};

// Runs until `stop` becomes true (or max_tasks are done). Returns the process exit status.
int run_worker(const WorkerOptions& options, const std::atomic<bool>& stop);

} // namespace umbra::worker
