// Tests of exact policy evaluation (rendezvous-spec.md section 4): the sparse linear solve, the
// trajectory walk and an independent Bellman iteration agree on random deterministic joint
// policies; the greedy policy of Q* reaches J*; a decentralized policy with full-information
// codebooks maps onto the joint policy it was built from.
#include "saic/evaluation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include "core/grid_cases.h"
#include "saic/codebook.h"
#include "saic/environment.h"
#include "saic/joint.h"
#include "saic/rng.h"

namespace saic {
namespace {

using test_util::CaseName;
using test_util::GridCase;
using test_util::Params;

// Grid dynamics written out here, independently of Rendezvous::NextCell (0-based cells).
int Move(int n, int cell, int action) {
  int x = cell % n, y = cell / n;
  switch (action) {
    case 0:
      x = std::min(x + 1, n - 1);
      break;
    case 1:
      x = std::max(x - 1, 0);
      break;
    case 2:
      y = std::min(y + 1, n - 1);
      break;
    case 3:
      y = std::max(y - 1, 0);
      break;
    default:
      break;
  }
  return x + n * y;
}

// V^pi by iterating V <- r + gamma V(next) over the non-terminal joint states.
std::vector<double> BellmanIteration(const EnvironmentParams& p, const std::vector<int>& joint,
                                     int iterations) {
  const int n = p.grid, cells = n * n, goal = p.goal - 1;
  std::vector<double> v(static_cast<std::size_t>(cells) * cells, 0.0), next_v = v;
  for (int it = 0; it < iterations; ++it) {
    for (int a = 0; a < cells; ++a)
      for (int b = 0; b < cells; ++b) {
        const int s = a * cells + b;
        if (a == goal || b == goal) continue;
        const int na = Move(n, a, joint[s] / 5), nb = Move(n, b, joint[s] % 5);
        const int arrived = (na == goal) + (nb == goal);
        double value = 0.0;
        if (arrived == 2)
          value = p.reward_both;
        else if (arrived == 1)
          value = p.reward_one;
        else
          value = p.gamma * v[static_cast<std::size_t>(na) * cells + nb];
        next_v[s] = value;
      }
    v.swap(next_v);
  }
  return v;
}

double StartAverage(const EnvironmentParams& p, const std::vector<double>& v) {
  const int cells = p.grid * p.grid, goal = p.goal - 1;
  double sum = 0.0;
  for (int a = 0; a < cells; ++a)
    for (int b = 0; b < cells; ++b)
      if (a != goal && b != goal) sum += v[static_cast<std::size_t>(a) * cells + b];
  return sum / ((cells - 1.0) * (cells - 1.0));
}

JointPolicy RandomPolicy(const Rendezvous& env, Rng& rng, int num_actions) {
  JointPolicy jp;
  jp.joint_action.resize(static_cast<std::size_t>(env.num_joint_states()));
  for (int& a : jp.joint_action) {
    const int a0 = static_cast<int>(rng.Below(static_cast<std::uint32_t>(num_actions)));
    const int a1 = static_cast<int>(rng.Below(static_cast<std::uint32_t>(num_actions)));
    a = JointAction(a0, a1);
  }
  return jp;
}

class EvaluationAgreementTest : public ::testing::TestWithParam<GridCase> {};

TEST_P(EvaluationAgreementTest, LinearTrajectoryAndBellmanAgree) {
  const GridCase c = GetParam();
  const Rendezvous env(Params(c.grid, c.goal));
  Rng rng(1000 + static_cast<std::uint64_t>(c.grid * 100 + c.goal));
  for (int trial = 0; trial < 6; ++trial) {
    // Uniform random policies over all 25 joint actions, and horizontal-only ones (right and
    // left): agents outside the goal's row never arrive, so many states end in cycles.
    const JointPolicy jp = RandomPolicy(env, rng, trial % 2 == 0 ? kNumActions : 2);
    std::vector<double> v_linear, v_traj;
    const double j_linear = EvaluateLinear(env, jp, &v_linear);
    const double j_traj = EvaluateTrajectory(env, jp, &v_traj);
    const std::vector<double> v_bellman = BellmanIteration(env.params(), jp.joint_action, 5000);
    ASSERT_EQ(v_linear.size(), v_bellman.size());
    ASSERT_EQ(v_traj.size(), v_bellman.size());
    EXPECT_NEAR(j_linear, j_traj, 1e-9) << "trial " << trial;
    EXPECT_NEAR(j_linear, StartAverage(env.params(), v_bellman), 1e-9) << "trial " << trial;
    EXPECT_NEAR(Evaluate(env, jp), j_linear, 1e-12);
    EXPECT_NEAR(AverageOverStart(env, v_bellman), j_linear, 1e-9);
    for (std::size_t s = 0; s < v_bellman.size(); ++s) {
      ASSERT_NEAR(v_linear[s], v_bellman[s], 1e-9) << "trial " << trial << " state " << s;
      ASSERT_NEAR(v_traj[s], v_bellman[s], 1e-9) << "trial " << trial << " state " << s;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Grids, EvaluationAgreementTest,
                         ::testing::Values(GridCase{2, 1}, GridCase{3, 5}, GridCase{4, 6},
                                           GridCase{5, 25}, GridCase{8, 22}),
                         CaseName);

TEST(EvaluationTest, AgreementWithOtherRewardsAndDiscount) {
  EnvironmentParams p = Params(5, 12);
  p.reward_one = 2.5;
  p.reward_both = 7.0;
  p.gamma = 0.75;
  const Rendezvous env(p);
  Rng rng(4242);
  for (int trial = 0; trial < 4; ++trial) {
    const JointPolicy jp = RandomPolicy(env, rng, kNumActions);
    std::vector<double> v_linear, v_traj;
    const double j_linear = EvaluateLinear(env, jp, &v_linear);
    const double j_traj = EvaluateTrajectory(env, jp, &v_traj);
    const std::vector<double> v_bellman = BellmanIteration(p, jp.joint_action, 5000);
    EXPECT_NEAR(j_linear, StartAverage(p, v_bellman), 1e-9);
    EXPECT_NEAR(j_traj, StartAverage(p, v_bellman), 1e-9);
    for (std::size_t s = 0; s < v_bellman.size(); ++s) {
      ASSERT_NEAR(v_linear[s], v_bellman[s], 1e-9) << "trial " << trial << " state " << s;
      ASSERT_NEAR(v_traj[s], v_bellman[s], 1e-9) << "trial " << trial << " state " << s;
    }
  }
}

TEST(EvaluationTest, HandBuiltPolicyValues) {
  // N = 8, goal 22 = (6,3). Policy: agent 0 always right, agent 1 always stays.
  const Rendezvous env{EnvironmentParams{}};
  JointPolicy jp;
  jp.joint_action.assign(static_cast<std::size_t>(env.num_joint_states()),
                         JointAction(kRight, kStay));
  std::vector<double> v;
  EvaluateLinear(env, jp, &v);
  // Agent 0 at (1,3) reaches the goal alone after 5 steps: gamma^4 * R1.
  EXPECT_NEAR(v[env.JointIndex(16, 0)], std::pow(0.9, 4), 1e-12);
  // Agent 0 in row 1 never arrives and agent 1 never moves: a cycle pays nothing.
  EXPECT_EQ(v[env.JointIndex(0, 5)], 0.0);
  // Agent 0 at (5,3) arrives at once.
  EXPECT_NEAR(v[env.JointIndex(20, 0)], 1.0, 1e-12);
  // Both stay forever: nothing.
  jp.joint_action.assign(jp.joint_action.size(), JointAction(kStay, kStay));
  EXPECT_EQ(EvaluateLinear(env, jp), 0.0);
  EXPECT_EQ(EvaluateTrajectory(env, jp), 0.0);
}

TEST(EvaluationTest, GreedyPolicyOfQStarIsOptimal) {
  for (const GridCase c : {GridCase{3, 5}, GridCase{4, 6}, GridCase{8, 22}, GridCase{6, 36}}) {
    const Rendezvous env(Params(c.grid, c.goal));
    const ValueIterationResult vi = ValueIteration(env);
    JointPolicy jp;
    jp.joint_action.resize(static_cast<std::size_t>(env.num_joint_states()));
    for (int s = 0; s < env.num_joint_states(); ++s) {
      const double* q = &vi.q[static_cast<std::size_t>(s) * kNumJointActions];
      jp.joint_action[s] = static_cast<int>(std::max_element(q, q + kNumJointActions) - q);
    }
    std::vector<double> v;
    EXPECT_NEAR(EvaluateLinear(env, jp, &v), vi.optimum, 1e-9) << c.grid << "/" << c.goal;
    EXPECT_NEAR(EvaluateTrajectory(env, jp), vi.optimum, 1e-9) << c.grid << "/" << c.goal;
    for (std::size_t s = 0; s < v.size(); ++s) ASSERT_NEAR(v[s], vi.v[s], 1e-9) << s;
  }
}

// Q^pi: for the greedy policy of Q* it is Q* (with and without slip); for any policy its entry at
// the policy's own action is V^pi, and one step of improvement on it does not lose.
TEST(EvaluationTest, PolicyQOfTheGreedyPolicyOfQStarIsQStar) {
  for (double slip : {0.0, 0.1}) {
    EnvironmentParams p = Params(5, 13);
    p.slip = slip;
    const Rendezvous env(p);
    const ValueIterationResult vi = ValueIteration(env);
    JointPolicy jp;
    jp.joint_action.resize(static_cast<std::size_t>(env.num_joint_states()));
    for (int s = 0; s < env.num_joint_states(); ++s) {
      const double* q = &vi.q[static_cast<std::size_t>(s) * kNumJointActions];
      jp.joint_action[s] = static_cast<int>(std::max_element(q, q + kNumJointActions) - q);
    }
    const std::vector<double> q = PolicyQ(env, jp);
    ASSERT_EQ(q.size(), vi.q.size());
    for (std::size_t k = 0; k < q.size(); ++k) ASSERT_NEAR(q[k], vi.q[k], 1e-9) << slip << " " << k;
  }
}

// Three agents (4 x 4: 4096 joint states x 125 joint actions): Q^pi of Q*'s greedy policy is Q*,
// and a random policy's Q^pi at its own action is its V^pi (EvaluateJoint).
TEST(EvaluationTest, PolicyQOfThreeAgents) {
  EnvironmentParams p = Params(4, 6);
  p.agents = 3;
  const Rendezvous env(p);
  const int actions = env.num_joint_actions();
  const ValueIterationResult vi = ValueIteration(env);
  JointPolicy greedy;
  greedy.joint_action.resize(static_cast<std::size_t>(env.num_joint_states()));
  for (int s = 0; s < env.num_joint_states(); ++s) {
    const double* q = &vi.q[static_cast<std::size_t>(s) * static_cast<std::size_t>(actions)];
    greedy.joint_action[s] = static_cast<int>(std::max_element(q, q + actions) - q);
  }
  const std::vector<double> q = PolicyQ(env, greedy);
  ASSERT_EQ(q.size(), vi.q.size());
  for (std::size_t k = 0; k < q.size(); ++k) ASSERT_NEAR(q[k], vi.q[k], 1e-9) << k;
  Rng rng(5);
  JointPolicy random;
  for (int s = 0; s < env.num_joint_states(); ++s)
    random.joint_action.push_back(static_cast<int>(rng.Below(static_cast<std::uint32_t>(actions))));
  std::vector<double> v;
  EvaluateJoint(env, random.joint_action, &v);
  const std::vector<double> qr = PolicyQ(env, random);
  PerAgent cells{};
  int checked = 0;
  for (int s = 0; s < env.num_joint_states(); ++s) {
    env.CellsOf(s, cells);
    if (env.AnyOnGoal(cells)) continue;
    ASSERT_NEAR(qr[static_cast<std::size_t>(s) * static_cast<std::size_t>(actions) +
                   static_cast<std::size_t>(random.joint_action[s])],
                v[s], 1e-9)
        << "state " << s;
    ++checked;
  }
  EXPECT_GT(checked, 3000);
}

// K agents: the discounted occupancy weighs each state's expected reward to J, J^pi = sum_s d(s)
// E[r | s, pi(s)], the reward from the spec's law (all on the goal R2, some R1) and, where moves
// slip, each agent's move carried out as chosen with 1 - p + p / 5 and as any other with p / 5,
// written out here; against exact evaluation, for the optimal and a random policy of three
// agents, without slip and with p = 0.1; 0 on the goal's states.
TEST(EvaluationTest, OccupancyOfThreeAgentsWeighsTheRewardsToJ) {
  for (double slip : {0.0, 0.1}) {
    EnvironmentParams p = Params(4, 6);
    p.agents = 3;
    p.slip = slip;
    const Rendezvous env(p);
    const int actions = env.num_joint_actions(), cells = env.num_cells(), goal = p.goal - 1;
    const ValueIterationResult vi = ValueIteration(env);
    JointPolicy greedy, random;
    Rng rng(5);
    for (int s = 0; s < env.num_joint_states(); ++s) {
      const double* q = &vi.q[static_cast<std::size_t>(s) * static_cast<std::size_t>(actions)];
      greedy.joint_action.push_back(static_cast<int>(std::max_element(q, q + actions) - q));
      random.joint_action.push_back(
          static_cast<int>(rng.Below(static_cast<std::uint32_t>(actions))));
    }
    const auto carried = [&](int chosen, int actual) {
      return (actual == chosen ? 1.0 - slip : 0.0) + slip / 5.0;
    };
    for (const JointPolicy* jp : {&greedy, &random}) {
      const std::vector<double> d = Occupancy(env, *jp);
      ASSERT_EQ(d.size(), static_cast<std::size_t>(env.num_joint_states()));
      double j = 0.0;
      for (int s = 0; s < env.num_joint_states(); ++s) {
        const int c[3] = {s / (cells * cells), s / cells % cells, s % cells};
        if (c[0] == goal || c[1] == goal || c[2] == goal) {
          EXPECT_EQ(d[s], 0.0);
          continue;
        }
        const int a[3] = {jp->joint_action[s] / 25, jp->joint_action[s] / 5 % 5,
                          jp->joint_action[s] % 5};
        for (int x = 0; x < 5; ++x)
          for (int y = 0; y < 5; ++y)
            for (int z = 0; z < 5; ++z) {
              const double w = carried(a[0], x) * carried(a[1], y) * carried(a[2], z);
              if (w == 0.0) continue;
              const int arrived = (Move(p.grid, c[0], x) == goal) +
                                  (Move(p.grid, c[1], y) == goal) + (Move(p.grid, c[2], z) == goal);
              j += d[s] * w * (arrived == 3 ? p.reward_both : arrived > 0 ? p.reward_one : 0.0);
            }
      }
      EXPECT_NEAR(j, EvaluateJoint(env, jp->joint_action), 1e-9) << "slip " << slip;
    }
  }
}

TEST(EvaluationTest, PolicyQAtThePolicysActionIsItsValue) {
  for (double slip : {0.0, 0.2}) {
    EnvironmentParams p = Params(4, 6);
    p.slip = slip;
    const Rendezvous env(p);
    Rng rng(17);
    const JointPolicy jp = RandomPolicy(env, rng, kNumActions);
    std::vector<double> v;
    const double j = EvaluateLinear(env, jp, &v);
    const std::vector<double> q = PolicyQ(env, jp);
    JointPolicy better = jp;
    for (int s = 0; s < env.num_joint_states(); ++s) {
      const double* row = &q[static_cast<std::size_t>(s) * kNumJointActions];
      ASSERT_NEAR(row[jp.joint_action[s]], v[s], 1e-9) << "state " << s;
      better.joint_action[s] =
          static_cast<int>(std::max_element(row, row + kNumJointActions) - row);
    }
    EXPECT_GT(EvaluateLinear(env, better), j + 1e-6) << "policy improvement, slip " << slip;
  }
}

TEST(EvaluationTest, SuboptimalPolicyIsBelowTheOptimum) {
  const Rendezvous env(Params(4, 6));
  const double optimum = ValueIteration(env).optimum;
  Rng rng(99);
  for (int trial = 0; trial < 20; ++trial)
    EXPECT_LT(EvaluateLinear(env, RandomPolicy(env, rng, kNumActions)), optimum - 1e-6);
}

TEST(EvaluationTest, FullInformationDecentralizedPolicyReproducesTheOptimum) {
  for (const GridCase c : {GridCase{3, 5}, GridCase{8, 22}, GridCase{5, 1}}) {
    const Rendezvous env(Params(c.grid, c.goal));
    const ValueIterationResult vi = ValueIteration(env);
    const int n = env.num_cells();
    JointPolicy optimal;
    optimal.joint_action.resize(static_cast<std::size_t>(env.num_joint_states()));
    for (int s = 0; s < env.num_joint_states(); ++s) {
      const double* q = &vi.q[static_cast<std::size_t>(s) * kNumJointActions];
      optimal.joint_action[s] = static_cast<int>(std::max_element(q, q + kNumJointActions) - q);
    }
    DecentralizedPolicy dp;
    dp.codebook = {FullInformationCodebook(env), FullInformationCodebook(env)};
    const int m = dp.codebook[0].num_codes();
    ASSERT_GE(m, n);
    // Codes not used by any cell get a different action so that a wrong lookup shows.
    for (auto& table : dp.action) table.assign(static_cast<std::size_t>(n) * m, kStay);
    for (int c0 = 0; c0 < n; ++c0)
      for (int c1 = 0; c1 < n; ++c1) {
        const int a = optimal.joint_action[env.JointIndex(c0, c1)];
        dp.action[0][static_cast<std::size_t>(c0) * m + c1] = JointActionOf(a, 0);
        dp.action[1][static_cast<std::size_t>(c1) * m + c0] = JointActionOf(a, 1);
      }
    const JointPolicy jp = ToJointPolicy(env, dp);
    ASSERT_EQ(jp.joint_action.size(), optimal.joint_action.size());
    for (int s = 0; s < env.num_joint_states(); ++s)
      ASSERT_EQ(jp.joint_action[s], optimal.joint_action[s]) << "state " << s;
    EXPECT_NEAR(EvaluateLinear(env, jp), vi.optimum, 1e-9) << c.grid << "/" << c.goal;
  }
}

TEST(EvaluationTest, ToJointPolicyUsesThePartnersCode) {
  // One-bit codebooks: agent 1 sends 1 in the right half; agent 0 moves right on code 1 and
  // left on code 0; agent 1 sends nothing useful and always goes up.
  const Rendezvous env(Params(4, 6));
  const int n = env.num_cells();
  DecentralizedPolicy dp;
  Codebook half;
  half.bits = 1;
  half.code.resize(static_cast<std::size_t>(n));
  for (int c = 0; c < n; ++c) half.code[c] = env.x_of(c) >= 2 ? 1 : 0;
  dp.codebook = {NoCommunicationCodebook(env), half};
  dp.action[0].assign(static_cast<std::size_t>(n) * 2, kLeft);
  for (int c = 0; c < n; ++c) dp.action[0][static_cast<std::size_t>(c) * 2 + 1] = kRight;
  dp.action[1].assign(static_cast<std::size_t>(n), kUp);
  const JointPolicy jp = ToJointPolicy(env, dp);
  for (int c0 = 0; c0 < n; ++c0)
    for (int c1 = 0; c1 < n; ++c1) {
      const int a = jp.joint_action[env.JointIndex(c0, c1)];
      EXPECT_EQ(JointActionOf(a, 0), env.x_of(c1) >= 2 ? kRight : kLeft) << c0 << "," << c1;
      EXPECT_EQ(JointActionOf(a, 1), kUp);
    }
}

}  // namespace
}  // namespace saic
