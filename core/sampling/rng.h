#pragma once
// Hashing and a small PCG32 stream. Every random decision in a render is a pure function of
// (scene seed, frame, pixel, sample index), which is what makes images bit-identical whatever the
// tile size, worker count or thread count.
#include <cstdint>

namespace umbra {

// 64-bit finaliser (SplitMix64): a strong, cheap mixer for building seeds from coordinates.
inline uint64_t mix64(uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    x ^= x >> 31;
    return x;
}
inline uint64_t hash_combine(uint64_t h, uint64_t v) {
    return mix64(h ^ (v + 0x9e3779b97f4a7c15ull));
}

class Pcg32 {
public:
    Pcg32() = default;
    Pcg32(uint64_t seed, uint64_t stream) { reset(seed, stream); }
    void reset(uint64_t seed, uint64_t stream) {
        state_ = 0;
        inc_ = (stream << 1u) | 1u;
        next();
        state_ += seed;
        next();
    }
    uint32_t next() {
        const uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
        const uint32_t rot = static_cast<uint32_t>(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((~rot + 1u) & 31));
    }
    // Uniform in [0, 1), never 1.
    float uniform() { return static_cast<float>(next() >> 8) * 0x1p-24f; }

private:
    uint64_t state_ = 0x853c49e6748fea9bull, inc_ = 0xda3e39cb94b95bdbull;
};

} // namespace umbra
