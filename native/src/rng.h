// Random numbers: a PCG32 generator whose streams derive from (seed, worker, chain).
#pragma once
#include <cstdint>
#include "math.h"

namespace tempera {

// SplitMix64 finaliser: turns structured keys (seed, worker, chain) into well-mixed bits.
inline uint64_t mix64(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}
inline uint64_t hash_key(uint64_t a, uint64_t b, uint64_t c = 0) {
    return mix64(mix64(mix64(a) ^ b) ^ c);
}

// PCG-XSH-RR 32 (O'Neill 2014): small state, good statistics, cheap to copy with a chain.
class Rng {
  public:
    Rng() { seed(0, 0); }
    Rng(uint64_t key, uint64_t stream) { seed(key, stream); }
    void seed(uint64_t key, uint64_t stream) {
        state_ = 0u;
        inc_ = (stream << 1u) | 1u;
        next_u32();
        state_ += key;
        next_u32();
    }
    uint32_t next_u32() {
        uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
    }
    // Uniform in [0, 1): 24 random mantissa bits never round up to 1.
    float uniform() { return float(next_u32() >> 8) * 0x1p-24f; }
    double uniform_double() {
        uint64_t hi = next_u32(), lo = next_u32();
        return double(((hi << 32) | lo) >> 11) * 0x1p-53;
    }

  private:
    uint64_t state_, inc_;
};

}  // namespace tempera
