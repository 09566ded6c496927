#pragma once
// Writes a streamed file under a temporary name, hashing as it goes, and renames it into place
// only when complete and (optionally) matching its expected SHA-256 and size: a reader never sees
// a partial or corrupt blob, tile or frame.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>

#include "proto/wire/sha256.h"

namespace umbra::wire {

class VerifiedFileWriter {
public:
    // `hash`: compute the content's SHA-256 while writing (needed to verify a blob; a spooled
    // tile is checked by decoding it instead).
    explicit VerifiedFileWriter(std::string final_path, bool hash = true);
    ~VerifiedFileWriter(); // removes the temporary file unless committed
    VerifiedFileWriter(const VerifiedFileWriter&) = delete;
    VerifiedFileWriter& operator=(const VerifiedFileWriter&) = delete;

    bool ok() const { return error_.empty(); }
    const std::string& error() const { return error_; }
    bool write(const void* data, size_t size);
    uint64_t size() const { return size_; }
    // Empty `sha256` / `size` < 0 skip those checks. False with error() set on any problem.
    bool commit(const std::string& sha256 = "", int64_t expected_size = -1) {
        return commit(sha256, expected_size, {});
    }
    struct CommitOptions {
        // fsync before the rename: the file survives a power loss. Without it the file still
        // survives the process being killed; the spool uses that and re-checks after a restart.
        bool durable = true;
        // Runs on the complete, closed temporary file before it gets its name; a non-empty
        // return refuses the file with that message.
        std::function<std::string(const std::string& temp_path)> check;
    };
    bool commit(const std::string& sha256, int64_t expected_size, const CommitOptions& options);
    const std::string& digest() const { return digest_; }

private:
    std::string final_, temp_, error_, digest_;
    std::FILE* f_ = nullptr;
    Sha256 hash_;
    uint64_t size_ = 0;
    bool hashing_ = true, committed_ = false;
};

} // namespace umbra::wire
