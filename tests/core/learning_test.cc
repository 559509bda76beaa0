// Learning by behaviour, end to end through saic::Experiment on a small grid: centralized
// Q-learning reaches the exact optimum, runs are reproducible from the seed, lockstep lanes learn
// too, and the full-information run is evaluated exactly (rendezvous-spec.md sections 3.1, 4).
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "saic/codebook.h"
#include "saic/environment.h"
#include "saic/evaluation.h"
#include "saic/experiment.h"

namespace saic {
namespace {

ExperimentParams SmallTask(int lanes = 1) {
  ExperimentParams p;
  p.environment.grid = 4;
  p.environment.goal = 6;
  p.episodes = 40000;
  p.lanes = lanes;
  return p;
}

TEST(LearningTest, CentralizedQLearningReachesTheOptimum) {
  const Experiment ex(SmallTask());
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const CentralizedRun run = ex.RunCentralized(seed);
    EXPECT_GE(run.objective / ex.optimum(), 0.99) << "seed " << seed;
    EXPECT_LE(run.objective, ex.optimum() + 1e-9) << "seed " << seed;
    // The reported objective is the exact value of the reported policy.
    EXPECT_NEAR(run.objective, EvaluateTrajectory(ex.env(), run.policy), 1e-9);
    // Every episode was recorded, and training returns are bounded by R2.
    ASSERT_EQ(run.record.returns.size(), 40000u);
    for (float r : run.record.returns) {
      ASSERT_GE(r, 0.0f);
      ASSERT_LE(r, 10.0f);
    }
    EXPECT_EQ(run.q.size(),
              static_cast<std::size_t>(ex.env().num_joint_states()) * kNumJointActions);
  }
}

TEST(LearningTest, SameSeedSameRunOtherSeedOtherRun) {
  const Experiment ex(SmallTask());
  const CentralizedRun a = ex.RunCentralized(7);
  const CentralizedRun b = ex.RunCentralized(7);
  const CentralizedRun c = ex.RunCentralized(8);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.visits, b.visits);
  EXPECT_EQ(a.record.returns, b.record.returns);
  EXPECT_EQ(a.policy.joint_action, b.policy.joint_action);
  EXPECT_EQ(a.objective, b.objective);
  EXPECT_NE(a.q, c.q);
  EXPECT_NE(a.record.returns, c.record.returns);
}

TEST(LearningTest, LanesLearnAndAreDeterministic) {
  const Experiment one(SmallTask(1));
  const Experiment four(SmallTask(4));
  const CentralizedRun r1 = one.RunCentralized(2);
  const CentralizedRun r4 = four.RunCentralized(2);
  const CentralizedRun r4b = four.RunCentralized(2);
  EXPECT_GE(r1.objective / one.optimum(), 0.95);
  EXPECT_GE(r4.objective / four.optimum(), 0.95);
  EXPECT_EQ(r4.q, r4b.q);
  EXPECT_EQ(r4.record.returns, r4b.record.returns);
  // Four lanes are a different (interleaved) run from one lane, but just as many episodes.
  EXPECT_NE(r1.q, r4.q);
  EXPECT_EQ(r4.record.returns.size(), 40000u);
}

TEST(LearningTest, ProgressIsReported) {
  ExperimentParams p = SmallTask();
  p.episodes = 25000;
  const Experiment ex(p);
  std::vector<std::int64_t> seen;
  ex.RunCentralized(1, [&](std::int64_t finished) { seen.push_back(finished); });
  EXPECT_EQ(seen, (std::vector<std::int64_t>{10000, 20000}));
}

TEST(LearningTest, FullInformationRunIsEvaluatedExactly) {
  ExperimentParams p = SmallTask();
  p.episodes = 5000;
  const Experiment ex(p);
  const DecentralizedRun run = ex.RunFullInformation(3);
  const int n = ex.env().num_cells();
  for (int i = 0; i < kNumAgents; ++i) {
    EXPECT_EQ(run.codebooks[i].code, FullInformationCodebook(ex.env()).code);
    EXPECT_EQ(run.received_codes[i], 16);
    EXPECT_EQ(run.q[i].size(), static_cast<std::size_t>(n) * 16 * kNumActions);
    EXPECT_EQ(run.policy.action[i].size(), static_cast<std::size_t>(n) * 16);
  }
  EXPECT_NEAR(run.objective, EvaluateLinear(ex.env(), ToJointPolicy(ex.env(), run.policy)), 1e-12);
  EXPECT_GT(run.objective, 0.0);
  EXPECT_LE(run.objective, ex.optimum() + 1e-9);
  EXPECT_EQ(run.record.returns.size(), 5000u);
}

}  // namespace
}  // namespace saic
