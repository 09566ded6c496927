#pragma once
// The worker's local content-addressed cache (--cache DIR): blobs fetched by hash, verified,
// kept under DIR/<aa>/<sha256>, and evicted least-recently-used first when the cache grows past
// its size bound (--cache-size). Blobs of the job in hand are never evicted.
#include <cstdint>
#include <functional>
#include <mutex>
#include <set>
#include <string>

namespace umbra::worker {

class AssetCache {
public:
    AssetCache(std::string dir, uint64_t max_bytes);
    // Streams the blob's bytes into `sink`; returns "" or an error.
    using Fetch = std::function<std::string(const std::string& sha256,
                                            const std::function<bool(const void*, size_t)>& sink)>;
    // The local path of the blob, fetching it first if absent. Throws std::runtime_error.
    std::string ensure(const std::string& sha256, uint64_t size, const Fetch& fetch);
    // Evicts LRU blobs until the cache fits, sparing `pinned`.
    void trim(const std::set<std::string>& pinned);
    uint64_t fetched_bytes() const { return fetched_; }

private:
    std::string path(const std::string& sha256) const;
    std::string dir_;
    uint64_t max_bytes_;
    uint64_t fetched_ = 0;
    std::mutex mu_;
};

} // namespace umbra::worker
