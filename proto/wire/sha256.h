#pragma once
// SHA-256 content addresses of assets (OpenSSL's EVP digest), as lowercase hex.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace umbra::wire {

class Sha256 {
public:
    Sha256();
    ~Sha256();
    Sha256(const Sha256&) = delete;
    Sha256& operator=(const Sha256&) = delete;
    void update(const void* data, size_t size); // not after hex()
    std::string hex(); // finishes the digest; later calls return the same value

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Hash of a whole file; throws std::runtime_error naming the file when it cannot be read.
std::string sha256_file(const std::string& path, uint64_t* size = nullptr);
bool is_sha256_hex(const std::string& s);

} // namespace umbra::wire
