#include "proto/wire/sha256.h"

#include <cstdio>
#include <openssl/evp.h>
#include <stdexcept>
#include <vector>

namespace umbra::wire {

struct Sha256::Impl {
    EVP_MD_CTX* ctx = nullptr;
    std::string digest; // set once finished
};

Sha256::Sha256() : impl_(std::make_unique<Impl>()) {
    impl_->ctx = EVP_MD_CTX_new();
    if (!impl_->ctx || EVP_DigestInit_ex(impl_->ctx, EVP_sha256(), nullptr) != 1)
        throw std::runtime_error("SHA-256: cannot initialise the digest");
}

Sha256::~Sha256() {
    EVP_MD_CTX_free(impl_->ctx);
}

void Sha256::update(const void* data, size_t size) {
    if (size && EVP_DigestUpdate(impl_->ctx, data, size) != 1)
        throw std::runtime_error("SHA-256: digest update failed");
}

std::string Sha256::hex() {
    if (!impl_->digest.empty()) return impl_->digest; // finished already: the same answer
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int n = 0;
    if (EVP_DigestFinal_ex(impl_->ctx, md, &n) != 1)
        throw std::runtime_error("SHA-256: digest failed");
    static const char* digits = "0123456789abcdef";
    std::string out;
    for (unsigned i = 0; i < n; ++i) out += digits[md[i] >> 4], out += digits[md[i] & 15];
    impl_->digest = out;
    return out;
}

std::string sha256_file(const std::string& path, uint64_t* size) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw std::runtime_error(path + ": cannot open for hashing");
    Sha256 h;
    std::vector<char> buf(1 << 20);
    uint64_t total = 0;
    size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) h.update(buf.data(), n), total += n;
    const bool bad = std::ferror(f);
    std::fclose(f);
    if (bad) throw std::runtime_error(path + ": read error while hashing");
    if (size) *size = total;
    return h.hex();
}

bool is_sha256_hex(const std::string& s) {
    if (s.size() != 64) return false;
    for (char c : s)
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
    return true;
}

} // namespace umbra::wire
