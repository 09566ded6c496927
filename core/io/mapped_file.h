#pragma once
// A read-only memory map of a whole file: spooled tiles are decoded in place instead of being
// copied into a buffer first (the merge reads every tile of every frame once).
#include <cstddef>
#include <cstdint>
#include <string>

namespace umbra {

class MappedFile {
public:
    // Throws std::runtime_error naming the file if it cannot be opened or mapped.
    explicit MappedFile(const std::string& path);
    ~MappedFile();
    MappedFile(const MappedFile&) = delete;
    MappedFile& operator=(const MappedFile&) = delete;

    const uint8_t* data() const { return data_; }
    size_t size() const { return size_; }

private:
    const uint8_t* data_ = nullptr;
    size_t size_ = 0;
};

} // namespace umbra
