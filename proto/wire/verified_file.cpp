#include "proto/wire/verified_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <unistd.h>

namespace umbra::wire {

VerifiedFileWriter::VerifiedFileWriter(std::string final_path, bool hash)
    : final_(std::move(final_path)), hashing_(hash) {
    static std::atomic<uint64_t> counter{0};
    temp_ = final_ + ".part." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    std::error_code ec;
    const auto dir = std::filesystem::path(final_).parent_path();
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    f_ = std::fopen(temp_.c_str(), "wb");
    if (!f_) error_ = temp_ + ": cannot create: " + std::strerror(errno);
}

VerifiedFileWriter::~VerifiedFileWriter() {
    if (f_) std::fclose(f_);
    if (!committed_) std::remove(temp_.c_str());
}

bool VerifiedFileWriter::write(const void* data, size_t size) {
    if (!ok()) return false;
    if (size && std::fwrite(data, 1, size, f_) != size) {
        error_ = final_ + ": write failed: " + std::strerror(errno);
        return false;
    }
    if (hashing_) hash_.update(data, size);
    size_ += size;
    return true;
}

bool VerifiedFileWriter::commit(const std::string& sha256, int64_t expected_size,
                                const CommitOptions& options) {
    if (!ok()) return false;
    if (hashing_) digest_ = hash_.hex();
    if (expected_size >= 0 && uint64_t(expected_size) != size_) {
        error_ = final_ + ": got " + std::to_string(size_) + " bytes, expected " +
                 std::to_string(expected_size);
        return false;
    }
    if (!sha256.empty() && (!hashing_ || sha256 != digest_)) {
        error_ = final_ + ": content hash " + digest_ + " does not match " + sha256;
        return false;
    }
    // Data on disk before the name: after a crash the final name holds all of it or nothing.
    if (std::fflush(f_) != 0 || (options.durable && ::fsync(fileno(f_)) != 0)) {
        error_ = final_ + ": flush failed: " + std::strerror(errno);
        return false;
    }
    const bool closed = std::fclose(f_) == 0;
    f_ = nullptr;
    if (!closed) {
        error_ = final_ + ": close failed: " + std::strerror(errno);
        return false;
    }
    if (options.check) {
        error_ = options.check(temp_);
        if (!error_.empty()) return false;
    }
    if (std::rename(temp_.c_str(), final_.c_str()) != 0) {
        error_ = final_ + ": rename failed: " + std::strerror(errno);
        return false;
    }
    committed_ = true;
    return true;
}

} // namespace umbra::wire
