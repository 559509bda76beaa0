// Tests of the rate-limited channel model (rendezvous-spec.md section 2): truncation to the C
// most significant bits, the statistics it keeps, seeded erasure and bit-flip impairments, and
// parameter validation.
#include "saic/channel_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "saic/check.h"
#include "saic/rng.h"

namespace saic {
namespace {

ChannelParams Budget(int c) {
  ChannelParams p;
  p.budget = c;
  return p;
}

TEST(ChannelModelTest, TruncationKeepsTheMostSignificantBits) {
  ChannelModel ch(Budget(1));
  Rng rng(1);
  const Delivery d = ch.Carry(3, 2, rng);  // 0b11 -> 0b1
  EXPECT_EQ(d.code, 1);
  EXPECT_EQ(d.bits, 1);
  EXPECT_FALSE(d.erased);
  EXPECT_EQ(ch.stats().messages, 1u);
  EXPECT_EQ(ch.stats().truncated, 1u);
  EXPECT_EQ(ch.stats().bits, 1u);
  // 0b10 -> 0b1, 0b01 -> 0b0.
  EXPECT_EQ(ch.Carry(2, 2, rng).code, 1);
  EXPECT_EQ(ch.Carry(1, 2, rng).code, 0);
  EXPECT_EQ(ch.stats().truncated, 3u);
}

TEST(ChannelModelTest, TruncationTable) {
  struct Case {
    int code, bits, budget, out, out_bits;
  };
  const std::vector<Case> cases = {
      {0b101101, 6, 2, 0b10, 2},
      {0b101101, 6, 4, 0b1011, 4},
      {0b101101, 6, 6, 0b101101, 6},
      {0b101101, 6, 9, 0b101101, 6},
      {7, 3, 0, 0, 0},
      {5, 3, 1, 1, 1},
      {0, 1, 1, 0, 1},
      {1, 1, 30, 1, 1},
  };
  for (const Case& c : cases) {
    ChannelModel ch(Budget(c.budget));
    Rng rng(1);
    const Delivery d = ch.Carry(c.code, c.bits, rng);
    EXPECT_EQ(d.code, c.out) << c.code << "/" << c.bits << " at " << c.budget;
    EXPECT_EQ(d.bits, c.out_bits) << c.code << "/" << c.bits << " at " << c.budget;
    EXPECT_EQ(ch.stats().truncated, c.bits > c.budget ? 1u : 0u);
    EXPECT_EQ(ch.stats().bits, static_cast<std::uint64_t>(c.out_bits));
  }
}

TEST(ChannelModelTest, WithinBudgetPassesUnchanged) {
  for (int budget = 2; budget <= 6; ++budget) {
    ChannelModel ch(Budget(budget));
    Rng rng(5);
    const Rng::State before = rng.state();
    for (int code = 0; code < 4; ++code) {
      const Delivery d = ch.Carry(code, 2, rng);
      EXPECT_EQ(d.code, code);
      EXPECT_EQ(d.bits, 2);
      EXPECT_FALSE(d.erased);
    }
    EXPECT_EQ(ch.stats().messages, 4u);
    EXPECT_EQ(ch.stats().truncated, 0u);
    EXPECT_EQ(ch.stats().bits, 8u);
    EXPECT_EQ(ch.stats().erased, 0u);
    EXPECT_EQ(ch.stats().flipped_bits, 0u);
    // No impairment: the RNG is not touched.
    EXPECT_EQ(rng.state(), before);
  }
}

TEST(ChannelModelTest, ZeroBitMessages) {
  ChannelModel ch(Budget(2));
  Rng rng(1);
  const Delivery d = ch.Carry(0, 0, rng);
  EXPECT_EQ(d.code, 0);
  EXPECT_EQ(d.bits, 0);
  EXPECT_EQ(ch.stats().bits, 0u);
}

TEST(ChannelModelTest, OutOfRangeCodesAreProgrammingErrors) {
  ChannelModel ch(Budget(2));
  Rng rng(1);
  EXPECT_THROW(ch.Carry(4, 2, rng), CheckError);
  EXPECT_THROW(ch.Carry(-1, 2, rng), CheckError);
  EXPECT_THROW(ch.Carry(0, -1, rng), CheckError);
}

TEST(ChannelModelTest, ErasureStatistics) {
  for (double p : {0.05, 0.3, 0.5}) {
    ChannelParams params = Budget(3);
    params.erasure = p;
    ChannelModel ch(params);
    Rng rng(11);
    const int n = 200000;
    std::uint64_t erased = 0;
    for (int m = 0; m < n; ++m) {
      const int code = m % 8;
      const Delivery d = ch.Carry(code, 3, rng);
      if (d.erased) {
        ++erased;
        ASSERT_EQ(d.code, 0);
      } else {
        ASSERT_EQ(d.code, code);
      }
    }
    const double se = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(static_cast<double>(erased), n * p, 5 * se) << "p " << p;
    EXPECT_EQ(ch.stats().erased, erased);
    EXPECT_EQ(ch.stats().messages, static_cast<std::uint64_t>(n));
    EXPECT_EQ(ch.stats().bits, 3 * (n - erased));  // erased messages carry nothing
    EXPECT_EQ(ch.stats().flipped_bits, 0u);
  }
}

TEST(ChannelModelTest, FlipStatistics) {
  for (double p : {0.01, 0.1, 0.4}) {
    ChannelParams params = Budget(4);
    params.flip = p;
    ChannelModel ch(params);
    Rng rng(13);
    const int n = 200000, bits = 4;
    std::vector<std::uint64_t> flips_per_bit(bits, 0);
    std::uint64_t flips = 0;
    for (int m = 0; m < n; ++m) {
      const int code = (m * 7) % 16;
      const Delivery d = ch.Carry(code, bits, rng);
      ASSERT_FALSE(d.erased);
      const int diff = d.code ^ code;
      for (int b = 0; b < bits; ++b)
        if (diff >> b & 1) ++flips_per_bit[b], ++flips;
    }
    const double total = static_cast<double>(n) * bits;
    EXPECT_NEAR(static_cast<double>(flips), total * p, 5 * std::sqrt(total * p * (1 - p)));
    EXPECT_EQ(ch.stats().flipped_bits, flips);
    for (int b = 0; b < bits; ++b)
      EXPECT_NEAR(static_cast<double>(flips_per_bit[b]), n * p, 5 * std::sqrt(n * p * (1 - p)))
          << "p " << p << " bit " << b;
  }
}

TEST(ChannelModelTest, FlipsApplyToTheCarriedBitsOnly) {
  // Every carried bit flips with probability 1: a 3-bit code truncated to 2 bits arrives as the
  // complement of its top two bits, and nothing outside 2 bits is touched.
  ChannelParams params = Budget(2);
  params.flip = 1.0;
  ChannelModel ch(params);
  Rng rng(1);
  for (int code = 0; code < 8; ++code) {
    const Delivery d = ch.Carry(code, 3, rng);
    EXPECT_EQ(d.bits, 2);
    EXPECT_EQ(d.code, (code >> 1) ^ 0b11) << code;
  }
  EXPECT_EQ(ch.stats().flipped_bits, 16u);
}

TEST(ChannelModelTest, ErasureAndFlipTogether) {
  ChannelParams params = Budget(2);
  params.erasure = 0.2;
  params.flip = 0.25;
  ChannelModel ch(params);
  Rng rng(17);
  const int n = 200000;
  for (int m = 0; m < n; ++m) ch.Carry(m % 4, 2, rng);
  const ChannelStats& st = ch.stats();
  EXPECT_NEAR(static_cast<double>(st.erased), n * 0.2, 5 * std::sqrt(n * 0.2 * 0.8));
  // Flips happen only on the messages that got through.
  const double carried = 2.0 * static_cast<double>(n - st.erased);
  EXPECT_EQ(static_cast<double>(st.bits), carried);
  EXPECT_NEAR(static_cast<double>(st.flipped_bits), carried * 0.25,
              5 * std::sqrt(carried * 0.25 * 0.75));
}

TEST(ChannelModelTest, SameSeedSameImpairments) {
  ChannelParams params = Budget(3);
  params.erasure = 0.3;
  params.flip = 0.2;
  ChannelModel a(params), b(params);
  Rng ra(99), rb(99);
  for (int m = 0; m < 1000; ++m) {
    const Delivery da = a.Carry(m % 8, 3, ra), db = b.Carry(m % 8, 3, rb);
    ASSERT_EQ(da.code, db.code);
    ASSERT_EQ(da.erased, db.erased);
  }
}

TEST(ChannelModelTest, SetParamsTakesEffect) {
  ChannelModel ch(Budget(3));
  Rng rng(1);
  EXPECT_EQ(ch.Carry(5, 3, rng).code, 5);
  ch.set_params(Budget(1));
  EXPECT_EQ(ch.params().budget, 1);
  EXPECT_EQ(ch.Carry(5, 3, rng).code, 1);
  EXPECT_EQ(ch.stats().messages, 2u);
}

TEST(ChannelModelTest, InvalidParamsThrow) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<ChannelParams> bad;
  bad.push_back({.budget = -1});
  bad.push_back({.budget = 31});
  bad.push_back({.budget = 2, .erasure = -0.1});
  bad.push_back({.budget = 2, .erasure = 1.5});
  bad.push_back({.budget = 2, .erasure = nan});
  bad.push_back({.budget = 2, .erasure = 0.0, .flip = -0.01});
  bad.push_back({.budget = 2, .erasure = 0.0, .flip = 1.01});
  bad.push_back({.budget = 2, .erasure = 0.0, .flip = nan});
  for (std::size_t i = 0; i < bad.size(); ++i) {
    EXPECT_THROW(Validate(bad[i]), InputError) << i;
    EXPECT_THROW(ChannelModel{bad[i]}, InputError) << i;
    ChannelModel ch;
    EXPECT_THROW(ch.set_params(bad[i]), InputError) << i;
    EXPECT_EQ(ch.params().budget, 2) << "a rejected set_params must not change the channel";
  }
  EXPECT_NO_THROW(Validate({.budget = 0, .erasure = 1.0, .flip = 1.0}));
  EXPECT_NO_THROW(Validate({.budget = 30, .erasure = 0.0, .flip = 0.0}));
  // Budgets per sender: each in range, and `budget` their smallest.
  EXPECT_NO_THROW(Validate({.budget = 1, .sender_budgets = {2, 1, 2}}));
  EXPECT_THROW(Validate({.budget = 2, .sender_budgets = {2, 1, 2}}), InputError);
  EXPECT_THROW(Validate({.budget = -1, .sender_budgets = {2, -1}}), InputError);
  EXPECT_THROW(Validate({.budget = 2, .sender_budgets = {2, 31}}), InputError);
  EXPECT_THROW(Validate({.budget = 1, .sender_budgets = {1, 1, 1, 1, 2}}), InputError);  // > 4
}

// Each sender's codes are carried under its own budget: truncation per sender, the counters
// shared.
TEST(ChannelModelTest, BudgetPerSender) {
  ChannelModel ch(WithSenderBudgets(Budget(2), std::vector<int>{2, 1, 3}));
  EXPECT_EQ(ch.params().budget, 1);
  Rng rng(1);
  const Delivery a = ch.Carry(0, 3, 2, rng);  // sender 1: 2 bits fit
  EXPECT_EQ(a.code, 3);
  EXPECT_EQ(a.bits, 2);
  const Delivery b = ch.Carry(1, 3, 2, rng);  // sender 2: 1 bit, the most significant
  EXPECT_EQ(b.code, 1);
  EXPECT_EQ(b.bits, 1);
  const Delivery c = ch.Carry(2, 5, 3, rng);  // sender 3: 3 bits fit
  EXPECT_EQ(c.code, 5);
  EXPECT_EQ(ch.stats().messages, 3u);
  EXPECT_EQ(ch.stats().truncated, 1u);
  EXPECT_EQ(ch.stats().bits, 6u);
}

// Budgets that are all equal are no budgets per sender (today's channel, bit for bit).
TEST(ChannelModelTest, EqualBudgetsPerSenderAreOneBudget) {
  const ChannelParams p = WithSenderBudgets(Budget(3), std::vector<int>{2, 2, 2});
  EXPECT_TRUE(p.sender_budgets.empty());
  EXPECT_EQ(p.budget, 2);
  EXPECT_EQ(p.budget_of(1), 2);
  const ChannelParams none = WithSenderBudgets(Budget(3), std::vector<int>{});
  EXPECT_TRUE(none.sender_budgets.empty());
  EXPECT_EQ(none.budget, 3);
  const ChannelParams uneven = WithSenderBudgets(Budget(3), std::vector<int>{0, 2});
  EXPECT_EQ(uneven.sender_budgets, (std::vector<int>{0, 2}));
  EXPECT_EQ(uneven.budget, 0);
  EXPECT_EQ(uneven.budget_of(1), 2);
}

// The combination the agents switch to: the largest trained one under every sender's budget.
TEST(ChannelModelTest, ChooseCombination) {
  auto all = [](int b) { return std::vector<int>(3, b); };
  const std::vector<std::vector<int>> uniform = {all(1), all(2), all(3)};
  auto pick = [](const std::vector<std::vector<int>>& trained, std::vector<int> budgets) {
    return ChooseCombination(trained, budgets);
  };
  EXPECT_EQ(pick(uniform, {3, 3, 3}), 2u);
  EXPECT_EQ(pick(uniform, {2, 2, 2}), 1u);
  EXPECT_EQ(pick(uniform, {3, 1, 3}), 0u);  // one sender at 1 bit: every agent at B = 1
  EXPECT_EQ(pick(uniform, {30, 2, 30}), 1u);
  EXPECT_EQ(pick(uniform, {0, 3, 3}), 0u);  // none fits: the smallest
  // Today's rule with one budget C: the largest trained B <= C, else the smallest.
  const std::vector<std::vector<int>> pair = {{1, 1}, {2, 2}};
  for (int c = 0; c <= 4; ++c) EXPECT_EQ(pick(pair, {c, c}), c >= 2 ? 1u : 0u) << c;
  // Uneven combinations: the one under every budget with the most bits.
  const std::vector<std::vector<int>> mixed = {all(1), {2, 1, 2}, all(2)};
  EXPECT_EQ(pick(mixed, {2, 1, 2}), 1u);
  EXPECT_EQ(pick(mixed, {2, 2, 2}), 2u);
  EXPECT_EQ(pick(mixed, {1, 2, 2}), 0u);
  EXPECT_THROW(pick({}, {1, 1}), CheckError);
}

}  // namespace
}  // namespace saic
