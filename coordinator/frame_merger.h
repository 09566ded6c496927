#pragma once
// Merges a frame whose last tile has landed: reads its spooled tiles in canonical task order,
// adds them into a frame buffer and writes the multi-part EXR (temporary name, then rename)
// under the output root. One background thread; frames queue up behind it.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <string>
#include <thread>

#include "coordinator/job_paths.h"
#include "coordinator/job_store.h"

namespace umbra::coord {

class FrameMerger {
public:
    // What it uses: the store's views and transitions, and the folder frames are written under.
    FrameMerger(JobStore& store, BlobFolder blobs, std::string output_root);
    ~FrameMerger();
    void enqueue(const std::string& job_id, int frame);
    std::atomic<uint64_t> frames_merged{0}, merge_micros{0}, bytes_merged{0};
    std::atomic<uint64_t> tiles_merged{0}, tile_render_micros{0}; // workers' render time
    // merge_micros split: building the frame's scene, reading + adding tiles, writing the EXR.
    std::atomic<uint64_t> load_micros{0}, add_micros{0}, write_micros{0};
    std::atomic<uint64_t> load_cpu_micros{0}, add_cpu_micros{0}, write_cpu_micros{0};

private:
    void run();
    void merge(const std::string& job_id, int frame);
    JobStore& store_;
    const BlobFolder blobs_;
    const std::string output_root_;
    std::mutex mu_;
    std::condition_variable cv_;
    std::deque<FrameRef> queue_;
    bool stop_ = false;
    std::thread thread_;
};

} // namespace umbra::coord
