// Deterministic random numbers for the analytic test volumes, the tests and
// the benchmarks. The standard library's engines are portable but its
// distributions are not (libstdc++, libc++ and MSVC turn the same engine
// output into different doubles and ints), so a seed would name a different
// test on another toolchain. SplitMix64 (Steele, Lea, Flood 2014) with the
// conversions written out here gives the same numbers everywhere.
#pragma once

#include <cstdint>

namespace closeup {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }

  // Uniform in [0, 1): the top 53 bits, each double of the form m * 2^-53.
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [lo, hi] (inclusive; lo <= hi). Multiply-shift on the
  // top 32 bits: the bias is below 2^-32 for the small ranges tests use.
  int uniform_int(int lo, int hi) {
    const std::uint64_t span = std::uint64_t(std::int64_t(hi) - lo) + 1;
    return int(std::int64_t(lo) + std::int64_t(((next() >> 32) * span) >> 32));
  }

 private:
  std::uint64_t state_;
};

}  // namespace closeup
