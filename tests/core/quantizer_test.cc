// Tests of the scalar quantizers: the exact weighted 1-D k-median against brute force over all
// groupings, and the properties of the weighted Lloyd-Max quantizer (monotone distortion,
// centroid and nearest-level conditions, contiguous groups, lossless when k is large enough).
#include "saic/quantizer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "saic/check.h"
#include "saic/rng.h"

namespace saic {
namespace {

// Best weighted k-median cost of one group: the optimal median is one of the group's values.
double GroupCost(const std::vector<double>& v, const std::vector<double>& w,
                 const std::vector<int>& members) {
  double best = std::numeric_limits<double>::infinity();
  bool any = false;
  for (int m : members) {
    if (w[m] <= 0.0) continue;
    any = true;
    double c = 0.0;
    for (int i : members) c += w[i] * std::abs(v[i] - v[m]);
    best = std::min(best, c);
  }
  return any ? best : 0.0;
}

double GroupingCost(const std::vector<double>& v, const std::vector<double>& w,
                    const std::vector<int>& group, int k) {
  double total = 0.0;
  for (int g = 0; g < k; ++g) {
    std::vector<int> members;
    for (std::size_t i = 0; i < group.size(); ++i)
      if (group[i] == g) members.push_back(static_cast<int>(i));
    total += GroupCost(v, w, members);
  }
  return total;
}

// Minimum over all k^n assignments of the points to k (possibly empty) groups.
double BruteForceKMedian(const std::vector<double>& v, const std::vector<double>& w, int k) {
  const int n = static_cast<int>(v.size());
  std::vector<int> group(static_cast<std::size_t>(n), 0);
  double best = std::numeric_limits<double>::infinity();
  while (true) {
    best = std::min(best, GroupingCost(v, w, group, k));
    int i = 0;
    while (i < n && ++group[i] == k) group[i++] = 0;
    if (i == n) break;
  }
  return best;
}

struct Instance {
  std::vector<double> values, weights;
};

// Random instances: values continuous or from a few integers (so that some are equal), weights
// positive, with some exactly zero.
Instance RandomInstance(Rng& rng, int n) {
  Instance in;
  const bool discrete = rng.Below(2) == 0;
  for (int i = 0; i < n; ++i) {
    in.values.push_back(discrete ? static_cast<double>(rng.Below(4)) : 10.0 * rng.Uniform() - 3.0);
    in.weights.push_back(rng.Below(5) == 0 ? 0.0 : 0.1 + rng.Uniform());
  }
  // At least one positive weight.
  if (std::all_of(in.weights.begin(), in.weights.end(), [](double x) { return x == 0.0; }))
    in.weights[0] = 1.0;
  return in;
}

int DistinctPositive(const Instance& in) {
  std::vector<double> v;
  for (std::size_t i = 0; i < in.values.size(); ++i)
    if (in.weights[i] > 0.0) v.push_back(in.values[i]);
  std::sort(v.begin(), v.end());
  return static_cast<int>(std::unique(v.begin(), v.end()) - v.begin());
}

TEST(KMedianTest, MatchesBruteForce) {
  Rng rng(2024);
  int checked = 0;
  for (int n = 1; n <= 8; ++n)
    for (int k = 1; k <= 3; ++k)
      for (int trial = 0; trial < 12; ++trial) {
        const Instance in = RandomInstance(rng, n);
        const Partition p = KMedian(in.values, in.weights, k);
        const double brute = BruteForceKMedian(in.values, in.weights, k);
        const double scale = 1e-9 * std::max(1.0, brute);
        ASSERT_NEAR(p.cost, brute, scale) << "n " << n << " k " << k << " trial " << trial;
        ASSERT_NEAR(KMedianCost(in.values, in.weights, p.group), p.cost, scale);
        ASSERT_NEAR(GroupingCost(in.values, in.weights, p.group, k), p.cost, scale);
        ASSERT_EQ(p.groups, std::min(k, DistinctPositive(in)));
        ASSERT_EQ(p.group.size(), in.values.size());
        ASSERT_EQ(p.centers.size(), static_cast<std::size_t>(p.groups));
        for (int g : p.group) {
          ASSERT_GE(g, 0);
          ASSERT_LT(g, p.groups);
        }
        ++checked;
      }
  EXPECT_EQ(checked, 8 * 3 * 12);
}

TEST(KMedianTest, GroupsAreNumberedByAscendingValue) {
  Rng rng(77);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + static_cast<int>(rng.Below(30));
    const int k = 1 + static_cast<int>(rng.Below(5));
    const Instance in = RandomInstance(rng, n);
    const Partition p = KMedian(in.values, in.weights, k);
    for (int g = 1; g < p.groups; ++g) ASSERT_LT(p.centers[g - 1], p.centers[g]) << trial;
    // Positive-weight points: a larger value never has a smaller group, equal values share one,
    // and every group has at least one of them; each center is a median of its group.
    std::vector<int> members_per_group(static_cast<std::size_t>(p.groups), 0);
    for (int i = 0; i < n; ++i) {
      if (in.weights[i] <= 0.0) continue;
      ++members_per_group[p.group[i]];
      for (int j = 0; j < n; ++j) {
        if (in.weights[j] <= 0.0) continue;
        if (in.values[i] < in.values[j]) {
          ASSERT_LE(p.group[i], p.group[j]) << trial;
        }
        if (in.values[i] == in.values[j]) {
          ASSERT_EQ(p.group[i], p.group[j]) << trial;
        }
      }
    }
    for (int g = 0; g < p.groups; ++g) {
      ASSERT_GT(members_per_group[g], 0) << trial;
      std::vector<int> members;
      for (int i = 0; i < n; ++i)
        if (p.group[i] == g && in.weights[i] > 0.0) members.push_back(i);
      double at_center = 0.0;
      for (int i : members) at_center += in.weights[i] * std::abs(in.values[i] - p.centers[g]);
      ASSERT_NEAR(at_center, GroupCost(in.values, in.weights, members), 1e-9) << trial;
    }
  }
}

TEST(KMedianTest, KnownPartition) {
  // Two clusters and an outlier: k = 3 separates them at cost 2 + 1 + 0; k = 2 merges the two
  // clusters (median 3: cost 18) rather than the outlier with the upper one (cost 2 + 20).
  const std::vector<double> v = {1, 2, 3, 10, 11, 30};
  const std::vector<double> w = {1, 1, 1, 1, 1, 1};
  const Partition p3 = KMedian(v, w, 3);
  EXPECT_EQ(p3.group, (std::vector<int>{0, 0, 0, 1, 1, 2}));
  EXPECT_NEAR(p3.cost, 2.0 + 1.0, 1e-12);
  EXPECT_EQ(p3.centers[0], 2.0);
  EXPECT_EQ(p3.centers[2], 30.0);
  const Partition p2 = KMedian(v, w, 2);
  EXPECT_EQ(p2.group, (std::vector<int>{0, 0, 0, 0, 0, 1}));
  EXPECT_NEAR(p2.cost, 18.0, 1e-12);
  EXPECT_EQ(p2.centers, (std::vector<double>{3, 30}));
  const Partition p1 = KMedian(v, w, 1);
  EXPECT_EQ(p1.group, (std::vector<int>(6, 0)));
  EXPECT_NEAR(p1.cost, KMedianCost(v, w, p1.group), 1e-12);
  EXPECT_EQ(p1.groups, 1);
}

TEST(KMedianTest, WeightsMoveTheMedian) {
  // A heavy point pulls its group's median onto itself.
  const std::vector<double> v = {0, 1, 2};
  const Partition p = KMedian(v, {1, 1, 5}, 1);
  EXPECT_EQ(p.centers[0], 2.0);
  EXPECT_NEAR(p.cost, 2.0 + 1.0, 1e-12);
}

TEST(KMedianTest, MoreGroupsThanValuesIsLossless) {
  const std::vector<double> v = {5, 1, 5, 3, 1};
  const Partition p = KMedian(v, {1, 2, 3, 4, 5}, 8);
  EXPECT_EQ(p.groups, 3);
  EXPECT_EQ(p.cost, 0.0);
  EXPECT_EQ(p.group, (std::vector<int>{2, 0, 2, 1, 0}));
  EXPECT_EQ(p.centers, (std::vector<double>{1, 3, 5}));
}

TEST(KMedianTest, NearlyEqualValuesShareAGroup) {
  // Within the relative tolerance 1e-9 values count as equal, even when k would separate them.
  const std::vector<double> v = {1.0, 1.0 + 1e-12, 2.0, 2.0 - 1e-12};
  const Partition p = KMedian(v, {1, 1, 1, 1}, 4);
  EXPECT_EQ(p.groups, 2);
  EXPECT_EQ(p.group[0], p.group[1]);
  EXPECT_EQ(p.group[2], p.group[3]);
  EXPECT_NE(p.group[0], p.group[2]);
}

TEST(KMedianTest, ZeroWeightPointsJoinTheNearestCenter) {
  const std::vector<double> v = {0, 0.5, 10, 9.5, 4, 6, -100, 100};
  const std::vector<double> w = {1, 1, 1, 1, 0, 0, 0, 0};
  const Partition p = KMedian(v, w, 2);
  ASSERT_EQ(p.groups, 2);
  EXPECT_EQ(p.group[0], 0);
  EXPECT_EQ(p.group[2], 1);
  EXPECT_EQ(p.group[4], 0);  // 4 is nearer the low center
  EXPECT_EQ(p.group[5], 1);  // 6 is nearer the high center
  EXPECT_EQ(p.group[6], 0);
  EXPECT_EQ(p.group[7], 1);
  // Zero-weight points cost nothing.
  EXPECT_NEAR(p.cost, 0.5 + 0.5, 1e-12);
}

TEST(KMedianTest, ZeroWeightPointEqualToAWeightedOneSharesItsGroup) {
  // Regression: a zero-weight point once took the nearest center (lower group on a tie)
  // without looking for a weighted point of the same value. Here the optimal partition
  // {0} | {1, 2} has centers 0 and 2, and the zero-weight copy of 1 must join the weighted 1.
  const std::vector<double> v = {0, 1, 2, 1};
  const std::vector<double> w = {1, 1, 2, 0};
  const Partition p = KMedian(v, w, 2);
  EXPECT_EQ(p.group[3], p.group[1]);
}

TEST(KMedianTest, DegenerateInputs) {
  // No positive weight: one group.
  const Partition none = KMedian({3, 1, 2}, {0, 0, 0}, 2);
  EXPECT_EQ(none.groups, 1);
  EXPECT_EQ(none.group, (std::vector<int>{0, 0, 0}));
  EXPECT_EQ(none.cost, 0.0);
  // A single point.
  const Partition one = KMedian({4}, {2}, 3);
  EXPECT_EQ(one.groups, 1);
  EXPECT_EQ(one.cost, 0.0);
  // Broken inputs are programming errors.
  EXPECT_THROW(KMedian({1, 2}, {1}, 2), CheckError);
  EXPECT_THROW(KMedian({1, 2}, {1, 1}, 0), CheckError);
  EXPECT_THROW(KMedian({1, 2}, {1, -1}, 2), CheckError);
  EXPECT_THROW(KMedian({1, std::numeric_limits<double>::quiet_NaN()}, {1, 1}, 2), CheckError);
}

TEST(KMedianCostTest, HandComputed) {
  const std::vector<double> v = {0, 1, 5, 6, 7};
  const std::vector<double> w = {1, 1, 1, 2, 1};
  EXPECT_NEAR(KMedianCost(v, w, {0, 0, 1, 1, 1}), 1.0 + (1.0 + 1.0), 1e-12);
  EXPECT_NEAR(KMedianCost(v, w, {0, 0, 0, 0, 0}), 5 + 4 + 0 + 2 + 2, 1e-12);  // median 5 or 6
  EXPECT_NEAR(KMedianCost(v, w, {0, 1, 2, 3, 4}), 0.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------

double Distortion(const std::vector<double>& v, const std::vector<double>& w, const Partition& p) {
  double d = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double e = v[i] - p.centers[p.group[i]];
    d += w[i] * e * e;
  }
  return d;
}

TEST(LloydMaxTest, DistortionTraceIsNonIncreasing) {
  Rng rng(31);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 2 + static_cast<int>(rng.Below(60));
    const int k = 1 + static_cast<int>(rng.Below(8));
    const Instance in = RandomInstance(rng, n);
    std::vector<double> trace;
    LloydOptions opt;
    opt.distortion_trace = &trace;
    const Partition p = LloydMax(in.values, in.weights, k, opt);
    ASSERT_FALSE(trace.empty());
    for (std::size_t t = 1; t < trace.size(); ++t)
      ASSERT_LE(trace[t], trace[t - 1] * (1 + 1e-12) + 1e-15) << "trial " << trial << " t " << t;
    EXPECT_NEAR(trace.back(), p.cost, 1e-12 * std::max(1.0, p.cost));
    EXPECT_NEAR(Distortion(in.values, in.weights, p), p.cost, 1e-9 * std::max(1.0, p.cost));
  }
}

TEST(LloydMaxTest, FixedPointConditions) {
  Rng rng(47);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 2 + static_cast<int>(rng.Below(60));
    const int k = 1 + static_cast<int>(rng.Below(8));
    const Instance in = RandomInstance(rng, n);
    const Partition p = LloydMax(in.values, in.weights, k);
    ASSERT_GE(p.groups, 1);
    ASSERT_LE(p.groups, k);
    ASSERT_EQ(p.centers.size(), static_cast<std::size_t>(p.groups));
    for (int g = 1; g < p.groups; ++g) ASSERT_LT(p.centers[g - 1], p.centers[g]) << trial;
    // Each level is the weighted centroid of its group.
    for (int g = 0; g < p.groups; ++g) {
      double sw = 0.0, sv = 0.0;
      for (int i = 0; i < n; ++i)
        if (p.group[i] == g) sw += in.weights[i], sv += in.weights[i] * in.values[i];
      ASSERT_GT(sw, 0.0) << "trial " << trial << " group " << g;
      ASSERT_NEAR(p.centers[g], sv / sw, 1e-9 * std::max(1.0, std::abs(p.centers[g]))) << trial;
    }
    // Each point (zero-weight ones too) is nearest to its own level.
    for (int i = 0; i < n; ++i) {
      const double own = std::abs(in.values[i] - p.centers[p.group[i]]);
      for (int g = 0; g < p.groups; ++g)
        ASSERT_LE(own, std::abs(in.values[i] - p.centers[g]) + 1e-9) << trial << " point " << i;
    }
  }
}

TEST(LloydMaxTest, GroupsAreContiguousIntervals) {
  Rng rng(53);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 2 + static_cast<int>(rng.Below(60));
    const int k = 1 + static_cast<int>(rng.Below(8));
    const Instance in = RandomInstance(rng, n);
    const Partition p = LloydMax(in.values, in.weights, k);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        if (in.values[i] < in.values[j]) {
          ASSERT_LE(p.group[i], p.group[j]) << trial;
        }
        if (in.values[i] == in.values[j] && in.weights[i] > 0 && in.weights[j] > 0) {
          ASSERT_EQ(p.group[i], p.group[j]) << trial;
        }
      }
  }
}

TEST(LloydMaxTest, EnoughLevelsGiveZeroDistortionWithUniformWeights) {
  for (int n : {1, 2, 5, 16, 63}) {
    std::vector<double> v(static_cast<std::size_t>(n)), w(static_cast<std::size_t>(n), 1.0);
    std::iota(v.begin(), v.end(), 1.0);
    for (int k : {n, n + 1, 2 * n + 3}) {
      const Partition p = LloydMax(v, w, k);
      EXPECT_EQ(p.cost, 0.0) << "n " << n << " k " << k;
      EXPECT_EQ(p.groups, n) << "n " << n << " k " << k;
      for (int i = 0; i < n; ++i) EXPECT_EQ(p.group[i], i);
    }
  }
}

TEST(LloydMaxTest, EnoughLevelsGiveZeroDistortionWithSkewedWeights) {
  // Levels started at the weighted quantiles would, with skewed weights, start several on the
  // same heavy atom and never separate them: {0, 1, 2} with weights {0.98, 0.01, 0.01} and
  // k = 3 would end with {0} | {1, 2}. The levels start on distinct atoms.
  const Partition p = LloydMax({0, 1, 2}, {0.98, 0.01, 0.01}, 3);
  EXPECT_EQ(p.cost, 0.0);
  EXPECT_EQ(p.groups, 3);
  Rng rng(61);
  int failures = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 1 + static_cast<int>(rng.Below(12));
    const Instance in = RandomInstance(rng, n);
    const int k = DistinctPositive(in) + static_cast<int>(rng.Below(3));
    if (LloydMax(in.values, in.weights, k).cost != 0.0) ++failures;
  }
  EXPECT_EQ(failures, 0);
}

TEST(LloydMaxTest, KnownTwoLevelQuantizer) {
  // Uniform weights on 1..8 with two levels: the optimal split is {1..4} | {5..8}.
  std::vector<double> v(8), w(8, 1.0);
  std::iota(v.begin(), v.end(), 1.0);
  const Partition p = LloydMax(v, w, 2);
  EXPECT_EQ(p.group, (std::vector<int>{0, 0, 0, 0, 1, 1, 1, 1}));
  EXPECT_NEAR(p.centers[0], 2.5, 1e-12);
  EXPECT_NEAR(p.centers[1], 6.5, 1e-12);
  EXPECT_NEAR(p.cost, 4 * (2.25 + 0.25) * 2 / 2, 1e-12);
}

}  // namespace
}  // namespace saic
