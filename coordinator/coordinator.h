#pragma once
// umbra-coordinator's parts wired together: the store, the blob folder, the spool, the merger,
// the lease sweeper and the gRPC services. main.cpp only parses flags and runs it.
#include <algorithm>
#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "coordinator/frame_merger.h"
#include "coordinator/histogram.h"
#include "coordinator/http_context.h"
#include "coordinator/job_paths.h"
#include "coordinator/job_store.h"
#include "coordinator/rpc_metrics.h"
#include "proto/wire/security.h"

namespace grpc {
class Server;
class Service;
} // namespace grpc

namespace umbra::coord {

struct CoordinatorOptions {
    std::string listen = "127.0.0.1:7878";
    std::string http; // HOST:PORT for /healthz and /metrics; empty: off
    std::string data_dir = "umbra-data";
    std::string output_root = ".";
    double lease_seconds = 30;
    int max_attempts = 3;        // see StorePolicy
    int max_worker_failures = 2; // see StorePolicy
    std::string port_file; // written with the bound gRPC port once listening (for --listen :0)
    // Security (docs/farm.md): tokens from files, TLS from PEM files.
    std::string token_file;        // both roles
    std::string client_token_file; // overrides token_file for clients (submit, status, ...)
    std::string worker_token_file; // overrides token_file for workers
    std::string tls_cert, tls_key, tls_client_ca;
    bool insecure = false;
    // Folders `umbra submit --shared` jobs may read in place; none: shared mode refused.
    std::vector<std::string> shared_roots; // allows a non-loopback --listen without any token
    // Submissions are validated by this program in a child process under these limits; empty:
    // umbra-validate beside the running program (docs/reliability.md).
    std::string validator;
    uint64_t validate_max_memory_mb = 2048;
    double validate_max_cpu_seconds = 60;
    double validate_timeout_seconds = 60;
    // The HTTP port: beyond loopback (or with http_auth) every route but /healthz needs the
    // client token; metrics_open leaves /metrics open too (a Prometheus without the token).
    bool http_auth = false;
    bool metrics_open = false;
    // Per-job bounds on what a client may ship.
    int max_job_assets = 100000;
    uint64_t max_job_asset_bytes = uint64_t(64) << 30;
};

class Coordinator {
public:
    explicit Coordinator(CoordinatorOptions options);
    ~Coordinator();

    // Binds and serves; returns the bound port. Throws std::runtime_error if it cannot listen.
    int start();
    void wait();
    void shutdown();

    const CoordinatorOptions& options() const { return opts_; }
    bool stopping() const { return stopping_; }
    const wire::ServerSecurity& security() const { return security_; }
    JobStore& store() { return *store_; }
    std::string blob_path(const std::string& sha256) const;
    BlobFolder blobs() const { return {opts_.data_dir + "/blobs"}; }
    // The program that validates submissions in a child process (see submission_check.h).
    const std::string& validator() const { return validator_; }
    std::string spool_dir() const { return opts_.data_dir + "/spool"; }
    void frame_ready(const std::string& job_id, int frame) { merger_->enqueue(job_id, frame); }
    // Queues every frame whose tiles have all landed but which is not written (start, retry).
    void merge_ready_frames();
    // Removes the spooled tiles of cancelled jobs (at cancel, and by the sweeper for uploads
    // that were in flight when the job was cancelled).
    void remove_cancelled_spool();
    // Time spent in each RPC's handler (/metrics, the farm-overhead benchmark).
    RpcCounters& rpc_counters() { return rpc_counters_; }
    FrameMerger& merger() { return *merger_; }
    // "busy" (holds a lease), "idle" (asked for work recently: an idle worker's long poll
    // returns every few seconds) or "lost" (silent longer than three heartbeats, at least 15 s).
    const char* worker_state(const StoreViews::WorkerInfo& w, double now) const {
        if (now - w.last_seen > std::max(15.0, 0.75 * opts_.lease_seconds)) return "lost";
        return w.task_id ? "busy" : "idle";
    }
    // What /metrics counts: accepted tiles (their render time and samples), refused tokens.
    FarmCounters counters;

private:
    void lock_store();
    CoordinatorOptions opts_;
    wire::ServerSecurity security_;
    std::unique_ptr<JobStore> store_;
    std::unique_ptr<FrameMerger> merger_;
    std::vector<std::unique_ptr<grpc::Service>> services_;
    std::unique_ptr<grpc::Server> server_;
    std::thread sweeper_;
    std::atomic<bool> stopping_{false};
    RpcCounters rpc_counters_;
    struct Http;
    std::unique_ptr<Http> http_;
    std::string validator_;
    int store_lock_fd_ = -1; // flock on DATA/lock: one coordinator per store
};

std::unique_ptr<grpc::Service> make_job_service(Coordinator& c);
std::unique_ptr<grpc::Service> make_worker_service(Coordinator& c);
std::unique_ptr<grpc::Service> make_asset_service(Coordinator& c);

} // namespace umbra::coord
