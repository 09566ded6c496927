#include "worker/asset_cache.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "proto/wire/sha256.h"
#include "proto/wire/verified_file.h"

namespace umbra::worker {

namespace fs = std::filesystem;

AssetCache::AssetCache(std::string dir, uint64_t max_bytes)
    : dir_(std::move(dir)), max_bytes_(max_bytes) {
    fs::create_directories(dir_);
}

std::string AssetCache::path(const std::string& sha) const {
    return dir_ + "/" + sha.substr(0, 2) + "/" + sha;
}

std::string AssetCache::ensure(const std::string& sha, uint64_t size, const Fetch& fetch) {
    if (!wire::is_sha256_hex(sha)) throw std::runtime_error("bad asset hash '" + sha + "'");
    std::lock_guard<std::mutex> l(mu_);
    const std::string p = path(sha);
    std::error_code ec;
    if (fs::is_regular_file(p, ec) && fs::file_size(p, ec) == size) {
        // Use time is the file's mtime: what LRU eviction sorts by.
        fs::last_write_time(p, fs::file_time_type::clock::now(), ec);
        return p;
    }
    wire::VerifiedFileWriter out(p);
    const std::string err = fetch(sha, [&](const void* d, size_t n) { return out.write(d, n); });
    if (!err.empty()) throw std::runtime_error("fetching asset " + sha + ": " + err);
    if (!out.commit(sha, int64_t(size)))
        throw std::runtime_error("fetching asset " + sha + ": " + out.error());
    fetched_ += size;
    return p;
}

void AssetCache::trim(const std::set<std::string>& pinned) {
    std::lock_guard<std::mutex> l(mu_);
    struct Entry {
        fs::path path;
        uint64_t size;
        fs::file_time_type used;
    };
    std::vector<Entry> entries;
    uint64_t total = 0;
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(dir_, ec)) {
        if (!e.is_regular_file(ec)) continue;
        const uint64_t sz = e.file_size(ec);
        entries.push_back({e.path(), sz, e.last_write_time(ec)});
        total += sz;
    }
    if (total <= max_bytes_) return;
    std::sort(entries.begin(), entries.end(),
              [](const Entry& a, const Entry& b) { return a.used < b.used; });
    for (const Entry& e : entries) {
        if (total <= max_bytes_) break;
        if (pinned.count(e.path.filename().string())) continue;
        if (fs::remove(e.path, ec)) total -= e.size;
    }
}

} // namespace umbra::worker
