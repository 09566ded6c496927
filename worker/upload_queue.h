#pragma once
// Sends finished tiles from a background thread so the worker renders its next tile while the
// last one is encoded, streamed and spooled: the worker's cores do not wait on the coordinator.
// At most one result waits or travels at a time, so memory stays at two tiles.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/film/tile.h"

namespace umbra::worker {

struct PendingResult {
    std::string worker_id, lease_id;
    int64_t task_id = 0;
    TileResult tile;
    std::vector<uint32_t> disabled_layers; // the frame's bootstrap pass decided these
    // An unreachable coordinator (restarting, say) is retried until then: the lease's end, as
    // far as the worker knows (its last heartbeat renewed it), after which the task is queued
    // again anyway.
    std::chrono::steady_clock::time_point retry_until;
};

class UploadQueue {
public:
    // `send` runs on the queue's thread, one result at a time, and handles its own errors.
    explicit UploadQueue(std::function<void(PendingResult&)> send);
    ~UploadQueue(); // sends what is queued, then stops
    UploadQueue(const UploadQueue&) = delete;
    UploadQueue& operator=(const UploadQueue&) = delete;

    // Waits until the previous result has been sent, then queues this one.
    void push(PendingResult result);
    // Waits until everything pushed has been sent.
    void drain();

private:
    void run();

    std::function<void(PendingResult&)> send_;
    std::mutex mu_;
    std::condition_variable cv_;
    std::optional<PendingResult> slot_;
    bool busy_ = false, stopping_ = false;
    std::thread thread_;
};

} // namespace umbra::worker
