// Tests of the exact centralized optimum: value iteration against the closed form
// J* = E[max(R2 gamma^(max d - 1), R1 gamma^(min d - 1))] (rendezvous-spec.md section 1) on
// several grids and goals, a reward setting where arriving alone wins, and the known J* of the
// paper's task.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ostream>
#include <string>
#include <vector>

#include "core/grid_cases.h"
#include "saic/environment.h"
#include "saic/evaluation.h"

namespace saic {
namespace {

using test_util::CaseName;
using test_util::GridCase;
using test_util::Params;

// The closed form written out here, from the spec, with the distances computed from the
// 1-based coordinates; `alone` allows the nearer agent to arrive alone.
double ClosedForm(const EnvironmentParams& p, bool alone) {
  const int n = p.grid;
  const int gx = (p.goal - 1) % n, gy = (p.goal - 1) / n;
  double sum = 0.0;
  int count = 0;
  for (int a = 0; a < n * n; ++a)
    for (int b = 0; b < n * n; ++b) {
      if (a == p.goal - 1 || b == p.goal - 1) continue;
      const int da = std::abs(a % n - gx) + std::abs(a / n - gy);
      const int db = std::abs(b % n - gx) + std::abs(b / n - gy);
      double v = p.reward_both * std::pow(p.gamma, std::max(da, db) - 1);
      if (alone) v = std::max(v, p.reward_one * std::pow(p.gamma, std::min(da, db) - 1));
      sum += v;
      ++count;
    }
  return sum / count;
}

class OptimumTest : public ::testing::TestWithParam<GridCase> {};

TEST_P(OptimumTest, ValueIterationMatchesClosedForm) {
  const GridCase c = GetParam();
  const Rendezvous env(Params(c.grid, c.goal));
  const ValueIterationResult vi = ValueIteration(env);
  EXPECT_NEAR(vi.optimum, env.ClosedFormOptimum(), 1e-9);
  EXPECT_NEAR(vi.optimum, ClosedForm(env.params(), true), 1e-9);
  EXPECT_GT(vi.iterations, 1);
  EXPECT_LT(vi.iterations, 100000);
  ASSERT_EQ(vi.v.size(), static_cast<std::size_t>(env.num_joint_states()));
  ASSERT_EQ(vi.q.size(), static_cast<std::size_t>(env.num_joint_states()) * kNumJointActions);
}

TEST_P(OptimumTest, StateValuesFollowTheDistances) {
  // With the default rewards, V*(s) = R2 gamma^(max(d0, d1) - 1) in every non-terminal state
  // (on these grids arriving together always beats arriving alone).
  const GridCase c = GetParam();
  const Rendezvous env(Params(c.grid, c.goal));
  const ValueIterationResult vi = ValueIteration(env);
  for (int c0 = 0; c0 < env.num_cells(); ++c0)
    for (int c1 = 0; c1 < env.num_cells(); ++c1) {
      const int s = env.JointIndex(c0, c1);
      if (c0 == env.goal() || c1 == env.goal()) {
        EXPECT_EQ(vi.v[s], 0.0);
        continue;
      }
      const int far = std::max(env.Distance(c0), env.Distance(c1));
      EXPECT_NEAR(vi.v[s], 10.0 * std::pow(0.9, far - 1), 1e-9) << c0 << "," << c1;
      const double* q = &vi.q[static_cast<std::size_t>(s) * kNumJointActions];
      EXPECT_NEAR(*std::max_element(q, q + kNumJointActions), vi.v[s], 1e-9);
    }
}

INSTANTIATE_TEST_SUITE_P(Grids, OptimumTest,
                         ::testing::Values(GridCase{2, 1}, GridCase{3, 5}, GridCase{4, 6},
                                           GridCase{5, 1}, GridCase{8, 22}, GridCase{8, 1},
                                           GridCase{6, 36}, GridCase{2, 4}, GridCase{7, 25}),
                         CaseName);

TEST(OptimumKnownValueTest, PaperTask) {
  const Rendezvous env{EnvironmentParams{}};
  EXPECT_NEAR(env.ClosedFormOptimum(), 6.162085337, 1e-6);
  EXPECT_NEAR(ValueIteration(env).optimum, 6.162085337, 1e-6);
}

TEST(OptimumAloneTest, ArrivingAloneCanBeatArrivingTogether) {
  // R2 = 1.5, R1 = 1, gamma = 0.5: when the distances differ, the nearer agent arriving alone
  // (gamma^(near-1)) is worth more than waiting for the partner (1.5 gamma^(far-1)).
  for (const GridCase c : {GridCase{4, 6}, GridCase{5, 13}, GridCase{8, 22}, GridCase{3, 1}}) {
    EnvironmentParams p = Params(c.grid, c.goal);
    p.reward_both = 1.5;
    p.reward_one = 1.0;
    p.gamma = 0.5;
    const Rendezvous env(p);
    const ValueIterationResult vi = ValueIteration(env);
    EXPECT_NEAR(vi.optimum, env.ClosedFormOptimum(), 1e-9) << c.grid << "/" << c.goal;
    EXPECT_NEAR(vi.optimum, ClosedForm(p, true), 1e-9) << c.grid << "/" << c.goal;
    // The case is real: "together only" undervalues it.
    EXPECT_GT(vi.optimum, ClosedForm(p, false) + 1e-3) << c.grid << "/" << c.goal;
  }
}

TEST(OptimumAloneTest, OtherRewardSettings) {
  struct Rewards {
    double both, one, gamma;
  };
  // Alone pays more than together; arriving alone is punished; every arrival is punished (then
  // never arriving, worth 0, is optimal).
  for (const Rewards r : {Rewards{0.5, 1.0, 0.9}, Rewards{10.0, -1.0, 0.9},
                          Rewards{-1.0, -2.0, 0.9}, Rewards{3.0, 2.9, 0.2}}) {
    for (const GridCase c : {GridCase{3, 5}, GridCase{4, 1}, GridCase{5, 13}}) {
      EnvironmentParams p = Params(c.grid, c.goal);
      p.reward_both = r.both;
      p.reward_one = r.one;
      p.gamma = r.gamma;
      const Rendezvous env(p);
      const double vi = ValueIteration(env).optimum;
      EXPECT_NEAR(vi, env.ClosedFormOptimum(), 1e-9)
          << r.both << "/" << r.one << "/" << r.gamma << " on " << c.grid << "/" << c.goal;
      if (r.both < 0 && r.one < 0) {
        EXPECT_NEAR(vi, 0.0, 1e-12);
      }
    }
  }
}

TEST(OptimumAloneTest, GreedyQStaysConsistentWithAloneArrival) {
  // N = 8, goal 22: agent 0 next to the goal, agent 1 far away. With R2 = 1.5, R1 = 1,
  // gamma = 0.5 the best joint action sends agent 0 in at once: Q* = R1.
  EnvironmentParams p;
  p.reward_both = 1.5;
  p.reward_one = 1.0;
  p.gamma = 0.5;
  const Rendezvous env(p);
  const ValueIterationResult vi = ValueIteration(env);
  const int s = env.JointIndex(20, 0);  // cells 21 (next to the goal) and 1
  EXPECT_NEAR(vi.v[s], 1.0, 1e-12);
  EXPECT_NEAR(vi.q[static_cast<std::size_t>(s) * kNumJointActions + JointAction(kRight, kStay)],
              1.0, 1e-12);
}

TEST(OptimumGammaTest, GammaZeroPaysOnlyTheFirstStep) {
  EnvironmentParams p = Params(4, 6);
  p.gamma = 0.0;
  const Rendezvous env(p);
  const ValueIterationResult vi = ValueIteration(env);
  EXPECT_NEAR(vi.optimum, env.ClosedFormOptimum(), 1e-12);
  EXPECT_NEAR(vi.optimum, ClosedForm(p, true), 1e-12);
  // Goal 6 = (2,2) has 4 neighbours among 15 start cells: both adjacent pays 10, one adjacent 1.
  const double q = 4.0 / 15.0;
  EXPECT_NEAR(vi.optimum, 10.0 * q * q + 1.0 * 2.0 * q * (1.0 - q), 1e-12);
}

}  // namespace
}  // namespace saic
