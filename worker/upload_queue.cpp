#include "worker/upload_queue.h"

namespace umbra::worker {

UploadQueue::UploadQueue(std::function<void(PendingResult&)> send)
    : send_(std::move(send)), thread_([this] { run(); }) {}

UploadQueue::~UploadQueue() {
    {
        std::lock_guard<std::mutex> l(mu_);
        stopping_ = true;
    }
    cv_.notify_all();
    thread_.join();
}

void UploadQueue::push(PendingResult result) {
    std::unique_lock<std::mutex> l(mu_);
    cv_.wait(l, [&] { return !slot_ && !busy_; });
    slot_ = std::move(result);
    cv_.notify_all();
}

void UploadQueue::drain() {
    std::unique_lock<std::mutex> l(mu_);
    cv_.wait(l, [&] { return !slot_ && !busy_; });
}

void UploadQueue::run() {
    std::unique_lock<std::mutex> l(mu_);
    for (;;) {
        cv_.wait(l, [&] { return slot_ || stopping_; });
        if (!slot_) return; // stopping with nothing left
        PendingResult r = std::move(*slot_);
        slot_.reset();
        busy_ = true;
        l.unlock();
        send_(r);
        l.lock();
        busy_ = false;
        cv_.notify_all();
    }
}

} // namespace umbra::worker
