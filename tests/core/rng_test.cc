// Tests of the seeded random streams (core/include/saic/rng.h): xoshiro256++, splitmix64 seeding
// and FNV-1a against published reference values; the derivation of a stream from (seed,
// purpose, agent, lane) pinned, distinct and independent across tuples; Below's range, its
// uniformity (chi-square, fixed seeds) and the absence of modulo bias; Uniform's 53 bits.
#include "saic/rng.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

namespace saic {
namespace {

// FNV-1a 64 test vectors (Fowler, Noll, Vo: the FNV reference's test suite).
static_assert(HashName("") == 0xcbf29ce484222325ULL);
static_assert(HashName("a") == 0xaf63dc4c8601ec8cULL);
static_assert(HashName("foobar") == 0x85944171f73967e8ULL);

TEST(RngTest, HashNameIsFnv1a) {
  EXPECT_EQ(HashName(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(HashName("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(HashName("foobar"), 0x85944171f73967e8ULL);
  EXPECT_NE(HashName("saic/b1"), HashName("saic/b2"));
}

// Seeding fills the state with splitmix64's first outputs (splitmix64.c, seed 0).
TEST(RngTest, SeedingIsSplitMix64) {
  const Rng::State want = {0xe220a8397b1dcdafULL, 0x6e789e6aa1b965f4ULL, 0x06c45d188009454fULL,
                           0xf88bb8a8724c81ecULL};
  EXPECT_EQ(Rng(0).state(), want);
  Rng r(5);
  r.Seed(0);
  EXPECT_EQ(r.state(), want);
}

// xoshiro256plusplus.c from the state {1, 2, 3, 4}: the vector every port checks against.
TEST(RngTest, NextIsXoshiro256PlusPlus) {
  Rng r;
  r.set_state({1, 2, 3, 4});
  const std::vector<std::uint64_t> want = {41943041ULL,
                                           58720359ULL,
                                           3588806011781223ULL,
                                           3591011842654386ULL,
                                           9228616714210784205ULL,
                                           9973669472204895162ULL,
                                           14011001112246962877ULL,
                                           12406186145184390807ULL,
                                           15849039046786891736ULL,
                                           10450023813501588000ULL};
  std::vector<std::uint64_t> got;
  for (std::size_t k = 0; k < want.size(); ++k) got.push_back(r.Next());
  EXPECT_EQ(got, want);
}

TEST(RngTest, StateRoundTripContinuesTheStream) {
  Rng r(9);
  for (int k = 0; k < 3; ++k) r.Next();
  const Rng::State saved = r.state();
  std::vector<std::uint64_t> first, again;
  for (int k = 0; k < 5; ++k) first.push_back(r.Next());
  r.set_state(saved);
  for (int k = 0; k < 5; ++k) again.push_back(r.Next());
  EXPECT_EQ(first, again);
  Rng copy;
  copy.set_state(saved);
  EXPECT_EQ(copy.Next(), first[0]);
}

// Every result and checkpoint depends on how a stream is derived, so the derivation is pinned:
// the states below come from an independent implementation of Stream's formula.
TEST(RngTest, StreamDerivationIsPinned) {
  EXPECT_EQ(Rng::Stream(1, 0, 0, 0).state(),
            (Rng::State{0xeb9bb914530613e0ULL, 0x34f3c0be76c6f32fULL, 0xa8a59aa38bbc0ab3ULL,
                        0x330d440de3c560f9ULL}));
  EXPECT_EQ(Rng::Stream(1, HashName("saic/b2"), 1, 3).state(),
            (Rng::State{0xa06a2dac7cea87deULL, 0xac7e9a73e98680deULL, 0xe2276cad76ab95cfULL,
                        0x9b5d78f51192d08cULL}));
  Rng r = Rng::Stream(7, HashName("centralized"), 100, 63);
  EXPECT_EQ(r.state(), (Rng::State{0xd319d3c7fffac638ULL, 0xf8022ef3c770d72dULL,
                                   0x6bfc841a354ddfb1ULL, 0x802089875bb14d86ULL}));
  EXPECT_EQ(r.Next(), 0x7ac7a9d1df246366ULL);
}

// Streams of distinct tuples differ, and the order of the components matters.
TEST(RngTest, DistinctTuplesGiveDistinctStreams) {
  std::set<Rng::State> states;
  std::size_t tuples = 0;
  for (std::uint64_t seed : {1, 2, 3})
    for (std::uint64_t purpose : {std::uint64_t{0}, HashName("saic/b1"), HashName("saic/b2")})
      for (std::uint64_t agent : {0, 1, 2, 100, 101, 200})
        for (std::uint64_t lane = 0; lane < 64; ++lane) {
          states.insert(Rng::Stream(seed, purpose, agent, lane).state());
          ++tuples;
        }
  EXPECT_EQ(states.size(), tuples);
  EXPECT_NE(Rng::Stream(1, 2, 3, 4).state(), Rng::Stream(1, 2, 4, 3).state());
  EXPECT_NE(Rng::Stream(1, 2, 3, 4).state(), Rng::Stream(2, 1, 3, 4).state());
  EXPECT_NE(Rng::Stream(1, 0, 0, 0).state(), Rng(1).state());
}

// Neighbouring streams (lanes l and l + 1, agents 1 and 2) are uncorrelated: their outputs
// agree in half of the bits, pair by pair and over all pairs.
TEST(RngTest, NeighbouringStreamsAreIndependent) {
  const int draws = 1000;
  double agree_all = 0.0, bits_all = 0.0;
  auto compare = [&](Rng a, Rng b) {
    double agree = 0.0;
    for (int k = 0; k < draws; ++k) agree += 64 - std::popcount(a.Next() ^ b.Next());
    const double bits = 64.0 * draws;
    // Per pair: 64000 bits, sd of the fraction 0.002; 5 sd.
    EXPECT_NEAR(agree / bits, 0.5, 0.01);
    agree_all += agree;
    bits_all += bits;
  };
  for (std::uint64_t lane = 0; lane < 63; ++lane)
    compare(Rng::Stream(1, 5, 1, lane), Rng::Stream(1, 5, 1, lane + 1));
  for (std::uint64_t lane = 0; lane < 16; ++lane)
    compare(Rng::Stream(1, 5, 1, lane), Rng::Stream(1, 5, 2, lane));
  compare(Rng::Stream(1, 5, 1, 0), Rng::Stream(2, 5, 1, 0));
  EXPECT_NEAR(agree_all / bits_all, 0.5, 0.002);  // 5.1 M bits: 9 sd
}

TEST(RngTest, BelowStaysInRange) {
  Rng r(3);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(r.Below(1), 0u);
  for (std::uint32_t n : {2u, 3u, 5u, 25u, 1000u, 0x80000000u, 0x80000001u, 0xffffffffu}) {
    std::uint32_t top = 0;
    for (int k = 0; k < 20000; ++k) {
      const std::uint32_t v = r.Below(n);
      ASSERT_LT(v, n) << "n = " << n;
      top = std::max(top, v);
    }
    // The top of the range is reached (it is not cut off): the largest of 20000 uniform draws
    // is below n (1 - 1/2000) with probability e^-10.
    EXPECT_GE(static_cast<double>(top), static_cast<double>(n - 1) * (1.0 - 1.0 / 2000.0))
        << "n = " << n;
  }
}

// The chi-square statistic of counts against a uniform expectation.
double ChiSquare(const std::vector<double>& counts) {
  double total = 0.0;
  for (double c : counts) total += c;
  const double expected = total / static_cast<double>(counts.size());
  double chi2 = 0.0;
  for (double c : counts) chi2 += (c - expected) * (c - expected) / expected;
  return chi2;
}

// Quantile of the chi-square distribution with df degrees of freedom at the standard normal
// quantile z (Wilson and Hilferty, 1931); z = +-3.09 bounds the two 0.1 % tails.
double ChiSquareQuantile(double df, double z) {
  const double a = 2.0 / (9.0 * df);
  return df * std::pow(1.0 - a + z * std::sqrt(a), 3);
}

// Uniform over [0, n): neither too far from flat nor too flat (a counter would be).
TEST(RngTest, BelowIsUniformByChiSquare) {
  std::uint64_t seed = 1;
  for (std::uint32_t n : {2u, 5u, 7u, 25u, 63u, 64u, 625u}) {
    Rng r(seed++);
    std::vector<double> counts(n, 0.0);
    const int draws = 200 * static_cast<int>(n);
    for (int k = 0; k < draws; ++k) counts[r.Below(n)] += 1.0;
    const double chi2 = ChiSquare(counts);
    const double df = n - 1.0;
    EXPECT_LT(chi2, ChiSquareQuantile(df, 3.09)) << "n = " << n;
    if (df >= 4) {
      EXPECT_GT(chi2, ChiSquareQuantile(df, -3.09)) << "n = " << n;
    }
  }
}

// Without the rejection step, n = 3 * 2^30 would give every value that is a multiple of 3 two
// of the 2^32 inputs and the others one: P(v % 3 == 0) = 1/2 instead of 1/3.
TEST(RngTest, BelowHasNoModuloBias) {
  Rng r(17);
  const std::uint32_t n = 3u << 30;
  const int draws = 30000;
  int multiples = 0;
  for (int k = 0; k < draws; ++k) multiples += r.Below(n) % 3 == 0;
  EXPECT_NEAR(multiples / static_cast<double>(draws), 1.0 / 3.0, 0.02);  // sd 0.0027
}

TEST(RngTest, UniformIsTheTop53BitsInTheUnitInterval) {
  Rng r(4), copy(4);
  std::vector<double> bins(10, 0.0);
  for (int k = 0; k < 20000; ++k) {
    const double u = r.Uniform();
    ASSERT_EQ(u, static_cast<double>(copy.Next() >> 11) * 0x1.0p-53);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    bins[static_cast<std::size_t>(u * 10.0)] += 1.0;
  }
  const double chi2 = ChiSquare(bins);
  EXPECT_LT(chi2, ChiSquareQuantile(9, 3.09));
  EXPECT_GT(chi2, ChiSquareQuantile(9, -3.09));
}

}  // namespace
}  // namespace saic
