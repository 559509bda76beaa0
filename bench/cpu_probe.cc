// cpu_probe: the soak's second control (docs/soak.md), beside bench/cpu_steadiness.sh. Every
// --every-ms it wakes up and times one fixed unit of work, and per --window-s window prints
// the units' mean and median time and how late the wake-ups were. Run it at a real-time
// priority, pinned (taskset -c N chrt -f 10 ...), so that nothing in this machine delays it:
//   - a late wake-up (late_1ms: more than 1 ms late) means the CPU was not there at all (the
//     host ran something else on it);
//   - a slower unit means the CPU ran slower: with the default unit, an integer hash chain in
//     registers, that is the core itself (clock, a busy sibling thread); with --memory-kb, a
//     pointer chase through a buffer that size, it is also the shared caches and memory.
// It takes about unit/every of one core (1 %).
//   cpu_probe [--seconds 600] [--window-s 10] [--every-ms 50] [--unit-us 500] [--memory-kb 0]
//             [--out FILE]
// Output (CSV after one comment line): t_s, units, mean_us, median_us, late_us (mean lateness of
// the wake-ups), late_1ms (wake-ups more than 1 ms late).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <numeric>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

// One unit: `n` rounds of a 64-bit mix (splitmix64's finalizer), each depending on the last.
std::uint64_t Work(std::uint64_t n, std::uint64_t x) {
  for (std::uint64_t i = 0; i < n; ++i) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    x ^= x >> 31;
  }
  return x;
}

// One unit with memory: `n` steps of a pointer chase through `ring`, a random cycle over a
// buffer larger than the caches are meant to hold for us, so each step is a dependent load
// whose time tells how busy the shared caches and memory are.
std::uint64_t Chase(std::uint64_t n, const std::vector<std::uint32_t>& ring, std::uint64_t x) {
  std::uint32_t i = static_cast<std::uint32_t>(x % ring.size());
  for (std::uint64_t k = 0; k < n; ++k) i = ring[i];
  return x + i;
}

double Micros(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cpu_probe: the CPU's speed over time, by timing a fixed unit of work"};
  double seconds = 600, window_s = 10;
  int every_ms = 50, unit_us = 500, memory_kb = 0;
  std::string out;
  app.add_option("--seconds", seconds, "how long to sample")->check(CLI::Range(1.0, 86400.0));
  app.add_option("--window-s", window_s, "report window")->check(CLI::Range(0.5, 3600.0));
  app.add_option("--every-ms", every_ms, "one unit this often")->check(CLI::Range(1, 10000));
  app.add_option("--unit-us", unit_us, "a unit's length at calibration")
      ->check(CLI::Range(10, 100000));
  app.add_option("--out", out, "CSV file (default: standard output)");
  app.add_option("--memory-kb", memory_kb,
                 "units chase pointers through a buffer this large (0: registers only)")
      ->check(CLI::Range(0, 4 * 1024 * 1024));
  CLI11_PARSE(app, argc, argv);

  std::FILE* f = stdout;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(nullptr, &std::fclose);
  if (!out.empty()) {
    file.reset(std::fopen(out.c_str(), "w"));
    if (!file) {
      std::fprintf(stderr, "cpu_probe: cannot write %s\n", out.c_str());
      return 2;
    }
    f = file.get();
  }

  std::vector<std::uint32_t> ring;
  if (memory_kb > 0) {  // one random cycle (Sattolo) through all slots
    ring.resize(static_cast<std::size_t>(memory_kb) * 1024 / sizeof(std::uint32_t));
    std::iota(ring.begin(), ring.end(), 0u);
    std::uint64_t r = 88172645463325252ULL;
    for (std::size_t i = ring.size() - 1; i > 0; --i) {
      r ^= r << 13, r ^= r >> 7, r ^= r << 17;
      std::swap(ring[i], ring[r % i]);
    }
  }
  auto unit = [&](std::uint64_t n, std::uint64_t x) {
    return ring.empty() ? Work(n, x) : Chase(n, ring, x);
  };
  // Calibration: the rounds that take --unit-us, from the fastest of 20 tries.
  std::uint64_t sink = 1, rounds = 1000;
  double best = 1e300;
  for (int i = 0; i < 20; ++i) {
    const auto t0 = Clock::now();
    sink = unit(rounds, sink);
    best = std::min(best, Micros(Clock::now() - t0));
  }
  rounds = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(static_cast<double>(rounds) * unit_us / std::max(best, 1e-3)));
  std::fprintf(f, "# cpu_probe: %llu %s per unit (about %d us), one unit every %d ms\n",
               static_cast<unsigned long long>(rounds),
               ring.empty() ? "hash rounds" : "pointer-chase steps", unit_us, every_ms);
  std::fprintf(f, "t_s,units,mean_us,median_us,late_us,late_1ms\n");
  std::fflush(f);

  const auto start = Clock::now();
  const auto end =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  const auto window =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(window_s));
  auto window_end = start + window;
  auto next = start;
  std::vector<double> units;
  double late_sum = 0;
  int late_n = 0;
  while (Clock::now() < end) {
    std::this_thread::sleep_until(next);
    const auto woke = Clock::now();
    const double late = Micros(woke - next);
    late_sum += late;
    late_n += late > 1000.0;
    next += std::chrono::milliseconds(every_ms);
    const auto t0 = Clock::now();
    sink = unit(rounds, sink);
    units.push_back(Micros(Clock::now() - t0));
    if (Clock::now() >= window_end) {
      std::vector<double> sorted = units;
      std::sort(sorted.begin(), sorted.end());
      const double mean =
          std::accumulate(units.begin(), units.end(), 0.0) / static_cast<double>(units.size());
      std::fprintf(f, "%.1f,%zu,%.1f,%.1f,%.1f,%d\n",
                   std::chrono::duration<double>(window_end - start).count(), units.size(), mean,
                   sorted[sorted.size() / 2], late_sum / static_cast<double>(units.size()), late_n);
      late_sum = 0;
      late_n = 0;
      std::fflush(f);
      units.clear();
      window_end += window;
    }
  }
  return sink == 0 ? 1 : 0;  // uses the result, so the work is not optimized away
}
