// The rate-limited channel between the agents (rendezvous-spec.md section 2).
//
// Agent i sends a B-bit code c_i in [0, 2^B). The channel carries at most C bits per step per
// direction. A code wider than C keeps its C most significant bits (code >> (B - C)): SAIC's
// codes are numbered by ascending value, so this degrades to a coarser code of the same kind.
// Optional impairments (seeded): erasure with probability p_erase (the receiver then sees code
// 0 and the erased flag), then independent bit flips with probability p_flip per carried bit.
// Delivery is accounted in one public method whatever the impairment model (style lesson 3).
// A budget per sender (rendezvous-spec.md section 7): C_j bounds sender j's codes on every link
// from j; without one every sender has C.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "saic/rng.h"

namespace saic {

// The largest budget C a channel takes, in bits per step per direction.
inline constexpr int kMaxBudget = 30;
// The most senders with a budget of their own (environment.h's kMaxAgents; runner.h checks).
inline constexpr int kMaxSenders = 4;
// The budget of a perfect channel (the full-information phase runs over one): wider than any
// code (codebook.h: at most 16 bits), so every code passes whole.
inline constexpr int kPerfectChannelBudget = 30;
static_assert(kPerfectChannelBudget <= kMaxBudget);

struct ChannelParams {
  int budget = 2;        // C, bits per step per direction
  double erasure = 0.0;  // probability a message is lost
  double flip = 0.0;     // probability each carried bit is inverted
  // C_j per sender j (0-based), where they differ; empty: `budget` for every sender. With
  // budgets per sender `budget` is their smallest (Validate checks).
  std::vector<int> sender_budgets{};

  int budget_of(int sender) const {
    return sender_budgets.empty() ? budget : sender_budgets[static_cast<std::size_t>(sender)];
  }
};

// The budgets per sender of a team of `agents` in canonical form: empty when all are equal
// (then `budget` is that value), else one per sender; `budget` always their smallest.
ChannelParams WithSenderBudgets(ChannelParams p, std::span<const int> budgets);

// Which trained combination the agents switch to under the budgets per sender: a combination
// is every sender's width B_j (trained[k][j]); it fits when B_j <= budgets[j] for every j. The
// index of the largest that fits (by total bits, then the first in `trained`), else of the
// smallest (every sender as narrow as trained; the channel then truncates). With every
// combination one B for all senders this is the largest trained B <= min_j C_j, as before
// budgets per sender. `trained` must not be empty.
std::size_t ChooseCombination(std::span<const std::vector<int>> trained,
                              std::span<const int> budgets);

struct ChannelStats {
  std::uint64_t messages = 0;
  std::uint64_t bits = 0;       // bits actually carried
  std::uint64_t truncated = 0;  // messages wider than the budget
  std::uint64_t erased = 0;
  std::uint64_t flipped_bits = 0;

  ChannelStats& operator+=(const ChannelStats& o) {
    messages += o.messages;
    bits += o.bits;
    truncated += o.truncated;
    erased += o.erased;
    flipped_bits += o.flipped_bits;
    return *this;
  }
};

struct Delivery {
  int code = 0;  // what the receiver reads, in [0, 2^min(B, C))
  int bits = 0;  // its width
  bool erased = false;
};

class ChannelModel {
 public:
  explicit ChannelModel(const ChannelParams& params = {});

  const ChannelParams& params() const { return params_; }
  void set_params(const ChannelParams& params);  // checked; takes effect on the next Carry
  const ChannelStats& stats() const { return stats_; }
  void set_stats(const ChannelStats& stats) { stats_ = stats; }  // a checkpoint's counters

  // Carries one code of width `bits` of sender `sender` (0-based) under its budget. rng is
  // used only when an impairment is on. Inline fast path for the ideal channel (no
  // impairment, the code fits the budget); all else, including the checks that fail, goes
  // through CarryGeneral.
  Delivery Carry(int sender, int code, int bits, Rng& rng) {
    const int budget = budget_of_[static_cast<std::size_t>(sender)];
    if (ideal_ && bits <= budget && bits >= 0 && code >= 0 && code < (1 << bits)) {
      ++stats_.messages;
      stats_.bits += static_cast<std::uint64_t>(bits);
      return Delivery{code, bits, false};
    }
    return CarryGeneral(code, bits, budget, rng);
  }
  // The same under `budget` (every sender's without budgets per sender).
  Delivery Carry(int code, int bits, Rng& rng) { return Carry(0, code, bits, rng); }

 private:
  Delivery CarryGeneral(int code, int bits, int budget, Rng& rng);
  bool ideal_ = true;                         // erasure == 0 and flip == 0
  std::array<int, kMaxSenders> budget_of_{};  // params_.budget_of(j), one load on the hot path
  ChannelParams params_;
  ChannelStats stats_;
};

void Validate(const ChannelParams& p);

}  // namespace saic
