#include "core/sampling/sampler.h"

namespace umbra {
namespace {

inline __attribute__((always_inline)) uint32_t reverse_bits(uint32_t x) {
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
    return __builtin_bswap32(x); // the byte order, in one instruction
}

// Laine-Karras style permutation: each output bit depends only on lower input bits, so applied to
// bit-reversed values it is an Owen scramble (Burley 2020, with his improved constants).
inline __attribute__((always_inline)) uint32_t laine_karras(uint32_t x, uint32_t seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

inline __attribute__((always_inline)) uint32_t owen_scramble(uint32_t x, uint32_t seed) {
    return reverse_bits(laine_karras(reverse_bits(x), seed));
}

// Sobol dimension 0 is the van der Corput sequence (the bit reversal of the index, folded into
// get1d/get2d below); dimension 1 has the generator v_k = v_{k-1} xor (v_{k-1} >> 1). Together
// they form a (0,2)-sequence in base 2.
// By bytes of the index: the index is scrambled, so its bits are random and a loop that tests
// them one by one mispredicts half of its branches (it was a tenth of a volume render's time).
// The product of the generator matrix with i is the xor of its products with i's four bytes.
struct Sobol1Tables {
    uint32_t by_byte[4][256];
    Sobol1Tables() {
        uint32_t v[32];
        v[0] = 1u << 31;
        for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
        for (int b = 0; b < 4; ++b)
            for (uint32_t x = 0; x < 256; ++x) {
                uint32_t r = 0;
                for (int j = 0; j < 8; ++j)
                    if (x >> j & 1u) r ^= v[8 * b + j];
                by_byte[b][x] = r;
            }
    }
};
const Sobol1Tables kSobol1;

uint32_t sobol1(uint32_t i) {
    const auto& t = kSobol1.by_byte;
    return t[0][i & 0xffu] ^ t[1][i >> 8 & 0xffu] ^ t[2][i >> 16 & 0xffu] ^ t[3][i >> 24];
}

float to_unit(uint32_t x) {
    return static_cast<float>(x >> 8) * 0x1p-24f;
}

} // namespace

Sampler::Sampler(const SampleKey& key)
    : index_(key.index), sobol_dimensions_(key.sobol_dimensions) {
    uint64_t h = mix64(key.seed + 0x51ed27ull);
    h = hash_combine(h, static_cast<uint64_t>(key.frame));
    h = hash_combine(h, static_cast<uint64_t>(static_cast<uint32_t>(key.px)));
    h = hash_combine(h, static_cast<uint64_t>(static_cast<uint32_t>(key.py)));
    pixel_hash_ = h;
    rng_.reset(hash_combine(h, key.index), h >> 1);
}

// Written out, dimension 0 of the shuffled index i' = owen(index) is
// owen(sobol0(i')) = reverse(LK(reverse(reverse(i')))) = reverse(LK(i')): two of the five bit
// reversals cancel.
float Sampler::get1d() {
    if (dimension_ >= sobol_dimensions_) return rng_.uniform();
    const uint64_t h = hash_combine(pixel_hash_, dimension_++);
    const uint32_t i = owen_scramble(index_, uint32_t(h));
    return to_unit(reverse_bits(laine_karras(i, uint32_t(h >> 32))));
}

float Sampler::time1d() const {
    const uint64_t h = hash_combine(pixel_hash_, 0x7d1e5a3bc9f0e1ull);
    const uint32_t i = owen_scramble(index_, uint32_t(h));
    return to_unit(reverse_bits(laine_karras(i, uint32_t(h >> 32))));
}

Vec2 Sampler::get2d() {
    if (dimension_ >= sobol_dimensions_) return {rng_.uniform(), rng_.uniform()};
    const uint64_t h = hash_combine(pixel_hash_, dimension_++);
    const uint64_t h2 = mix64(h);
    const uint32_t i = owen_scramble(index_, uint32_t(h));
    return {to_unit(reverse_bits(laine_karras(i, uint32_t(h >> 32)))),
            to_unit(owen_scramble(sobol1(i), uint32_t(h2)))};
}

} // namespace umbra
