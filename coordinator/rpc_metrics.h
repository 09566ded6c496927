#pragma once
// Time and count per RPC, for /metrics and the farm-overhead benchmark. The per-task RPCs (lease,
// heartbeat, complete, fail) are what the farm costs per tile; submissions and client calls are
// once per job or per user and are reported apart.
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>

namespace umbra::coord {

enum class Rpc {
    kRegister,
    kLease,
    kHeartbeat,
    kComplete,
    kFail,
    kSubmit,
    kGetJob,
    kListJobs,
    kWatchJob,
    kCancelJob,
    kFetchOutput,
    kHasBlobs,
    kUploadBlob,
    kFetchBlob,
    kCount
};

const char* rpc_name(Rpc rpc);
bool rpc_is_per_task(Rpc rpc);

struct RpcCounter {
    // Wall time includes waiting for a core (on a box shared with render threads); CPU time is
    // what the handler itself consumed.
    std::atomic<uint64_t> micros{0}, cpu_micros{0}, calls{0};
};

// CPU time of the calling thread (gRPC runs each synchronous handler on one thread).
uint64_t thread_cpu_micros();

using RpcCounters = std::array<RpcCounter, size_t(Rpc::kCount)>;

// Adds the time from construction to destruction to one RPC's counter.
class RpcTimer {
public:
    RpcTimer(RpcCounters& counters, Rpc rpc)
        : counter_(counters[size_t(rpc)]), start_(std::chrono::steady_clock::now()),
          cpu_start_(thread_cpu_micros()) {}
    ~RpcTimer() {
        counter_.micros += uint64_t(std::chrono::duration_cast<std::chrono::microseconds>(
                                        std::chrono::steady_clock::now() - start_)
                                        .count());
        counter_.cpu_micros += thread_cpu_micros() - cpu_start_;
        counter_.calls++;
    }
    RpcTimer(const RpcTimer&) = delete;
    RpcTimer& operator=(const RpcTimer&) = delete;

private:
    RpcCounter& counter_;
    std::chrono::steady_clock::time_point start_;
    uint64_t cpu_start_;
};

} // namespace umbra::coord
