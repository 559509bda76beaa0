// Tests of the phase runner (core/include/saic/runner.h): the runner's bookkeeping (truncations,
// tail visits).
#include "saic/runner.h"

#include <gtest/gtest.h>

#include <cstdint>

#include "saic/environment.h"
#include "saic/learner.h"

namespace saic {
namespace {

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

}  // namespace
}  // namespace saic
