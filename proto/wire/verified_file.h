#pragma once
// Writes a streamed file under a temporary name, hashing as it goes, and renames it into place
// only when complete and (optionally) matching its expected SHA-256 and size: a reader never sees
// a partial or corrupt blob, tile or frame.
#include <cstdint>
#include <cstdio>
#include <string>

#include "proto/wire/sha256.h"

namespace umbra::wire {

class VerifiedFileWriter {
public:
    explicit VerifiedFileWriter(std::string final_path);
    ~VerifiedFileWriter(); // removes the temporary file unless committed
    VerifiedFileWriter(const VerifiedFileWriter&) = delete;
    VerifiedFileWriter& operator=(const VerifiedFileWriter&) = delete;

    bool ok() const { return error_.empty(); }
    const std::string& error() const { return error_; }
    bool write(const void* data, size_t size);
    uint64_t size() const { return size_; }
    // Empty `sha256` / `size` < 0 skip those checks. False with error() set on any problem.
    bool commit(const std::string& sha256 = "", int64_t expected_size = -1);
    const std::string& digest() const { return digest_; }

private:
    std::string final_, temp_, error_, digest_;
    std::FILE* f_ = nullptr;
    Sha256 hash_;
    uint64_t size_ = 0;
    bool committed_ = false;
};

} // namespace umbra::wire
