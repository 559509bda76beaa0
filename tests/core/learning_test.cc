// End-to-end tests of centralized Q-learning through saic::Experiment on a small grid: it
// reaches the exact optimum, runs are reproducible from the seed, and lockstep lanes learn too
// (rendezvous-spec.md sections 3.1 and 4); and the phase runner's bookkeeping.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "saic/check.h"
#include "saic/codebook.h"
#include "saic/environment.h"
#include "saic/evaluation.h"
#include "saic/experiment.h"
#include "saic/runner.h"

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

TEST(LearningTest, ExperimentUsesTheExactOptimum) {
  const Experiment ex(SmallTask());
  EXPECT_NEAR(ex.optimum(), ex.env().ClosedFormOptimum(), 1e-9);
  EXPECT_GT(ex.optimum(), 0.0);
  // The environment's gamma reaches the learners.
  ExperimentParams p = SmallTask();
  p.environment.gamma = 0.8;
  const Experiment ex2(p);
  EXPECT_EQ(ex2.params().centralized.gamma, 0.8);
  EXPECT_EQ(ex2.params().decentralized.gamma, 0.8);
  EXPECT_EQ(ex2.params().full_information.gamma, 0.8);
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

TEST(RunnerTest, StepCapTruncatesTrainingEpisodes) {
  // A cap of one step: every episode is one step long, and those that do not reach the goal
  // at once are truncated.
  EnvironmentParams ep;
  ep.grid = 4;
  ep.goal = 6;
  ep.step_cap = 1;
  const Rendezvous env(ep);
  for (int lanes : {1, 3}) {
    PhaseOptions opt;
    opt.episodes = 3000;
    opt.lanes = lanes;
    opt.seed = 5;
    CentralizedTeam team(env, LearnerParams{}, opt);
    const PhaseRecord rec = RunPhase(env, team, opt);
    EXPECT_EQ(rec.steps, 3000) << lanes;
    std::int64_t arrived = 0;
    for (float r : rec.returns) {
      ASSERT_TRUE(r == 0.0f || r == 1.0f || r == 10.0f) << r;
      arrived += r != 0.0f;
    }
    EXPECT_EQ(rec.truncated_episodes, 3000 - arrived) << lanes;
    EXPECT_GT(arrived, 0);
    EXPECT_GT(rec.truncated_episodes, 0);
  }
}

TEST(RunnerTest, VisitsCountTheTailOfThePhase) {
  EnvironmentParams ep;
  ep.grid = 4;
  ep.goal = 6;
  const Rendezvous env(ep);
  PhaseOptions opt;
  opt.episodes = 2000;
  opt.visit_tail_fraction = 1.0;  // every step
  CentralizedTeam team(env, LearnerParams{}, opt);
  const PhaseRecord rec = RunPhase(env, team, opt);
  for (int i = 0; i < kNumAgents; ++i) {
    double total = 0.0;
    for (double v : rec.visits[i]) total += v;
    EXPECT_EQ(total, static_cast<double>(rec.steps)) << i;
    EXPECT_EQ(rec.visits[i][5], 0.0) << "an agent never acts from the goal";
  }
}

TEST(RunnerTest, MeanReturn) {
  const std::vector<float> r = {1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(MeanReturn(r, 0, 4), 2.5);
  EXPECT_DOUBLE_EQ(MeanReturn(r, 1, 3), 2.5);
  EXPECT_DOUBLE_EQ(MeanReturn(r, 3, 4), 4.0);
  EXPECT_THROW(MeanReturn(r, 2, 2), CheckError);
  EXPECT_THROW(MeanReturn(r, 0, 5), CheckError);
}

TEST(LearningTest, ExperimentValidatesItsParameters) {
  auto with = [](auto edit) {
    ExperimentParams p = SmallTask();
    edit(p);
    return p;
  };
  const std::vector<ExperimentParams> bad = {
      with([](ExperimentParams& p) { p.episodes = 0; }),
      with([](ExperimentParams& p) { p.lanes = 0; }),
      with([](ExperimentParams& p) { p.bits = 0; }),
      with([](ExperimentParams& p) { p.bits = 3; }),  // over the budget of 2
      with([](ExperimentParams& p) { p.environment.goal = 17; }),
      with([](ExperimentParams& p) { p.centralized.alpha = 0.0; }),
      with([](ExperimentParams& p) { p.cic_tail_fraction = 0.0; }),
  };
  for (std::size_t i = 0; i < bad.size(); ++i) {
    EXPECT_THROW(Validate(bad[i]), InputError) << i;
    EXPECT_THROW(Experiment{bad[i]}, InputError) << i;
  }
}

}  // namespace
}  // namespace saic
