// Seeded random streams: xoshiro256++ (Blackman & Vigna, 2019) seeded through splitmix64.
//
// One seed decides a run. Every consumer of randomness owns its own stream, derived from
// (seed, purpose, agent, lane), so a result never depends on how many threads ran, which other
// schemes ran beside it, or in which process (in-process lab or a DDS agent) the code ran.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace saic {

// FNV-1a of a name: turns a phase name ("saic/b2") into a stream purpose.
constexpr std::uint64_t HashName(std::string_view s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

class Rng {
 public:
  using State = std::array<std::uint64_t, 4>;

  explicit Rng(std::uint64_t seed = 1) { Seed(seed); }

  // The stream for one consumer of randomness. Distinct tuples give independent streams.
  static Rng Stream(std::uint64_t seed, std::uint64_t purpose, std::uint64_t agent,
                    std::uint64_t lane) {
    std::uint64_t x = seed;
    std::uint64_t h = SplitMix(x);
    x ^= purpose + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h = SplitMix(x);
    x ^= agent + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h = SplitMix(x);
    x ^= lane + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    return Rng(SplitMix(x));
  }

  void Seed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& w : s_) w = SplitMix(x);
  }

  std::uint64_t Next() {
    const std::uint64_t result = Rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  // Uniform integer in [0, n), n >= 1 (Lemire's multiply-shift with rejection).
  std::uint32_t Below(std::uint32_t n) {
    std::uint64_t m = (Next() >> 32) * static_cast<std::uint64_t>(n);
    auto low = static_cast<std::uint32_t>(m);
    if (low < n) {
      const std::uint32_t threshold = static_cast<std::uint32_t>(-n) % n;
      while (low < threshold) {
        m = (Next() >> 32) * static_cast<std::uint64_t>(n);
        low = static_cast<std::uint32_t>(m);
      }
    }
    return static_cast<std::uint32_t>(m >> 32);
  }

  // Uniform double in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

  const State& state() const { return s_; }
  void set_state(const State& s) { s_ = s; }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t SplitMix(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  State s_{};
};

}  // namespace saic
