// Codebook ceilings: for every codebook tried, the proven bound >= the planner's best policy
// >= the learned policy; and both ceilings are exact for a lossless codebook.
#include "saic/ceilings.h"

#include <gtest/gtest.h>

#include "saic/experiment.h"
#include "saic/plan.h"

namespace saic {
namespace {

ExperimentParams Small() {
  ExperimentParams p;
  p.environment.grid = 5;
  p.environment.goal = 7;
  p.episodes = 20000;
  p.centralized.alpha = 1.0;
  p.decentralized.alpha = 0.2;
  p.decentralized.update = UpdateRule::kHysteretic;
  p.decentralized.exploration = Exploration::kEpsilonGreedy;
  p.full_information = p.decentralized;
  return p;
}

TEST(Ceilings, BoundAbovePlannerAboveLearned) {
  const Experiment ex(Small());
  const CentralizedRun central = ex.RunCentralized(1);
  const DecentralizedRun full = ex.RunFullInformation(1);
  for (Scheme s : {Scheme::kSaic, Scheme::kCic, Scheme::kPac})
    for (int bits : {1, 2}) {
      SCOPED_TRACE(SchemeName(s) + " B=" + std::to_string(bits));
      const auto cb = ex.Codebooks(s, bits, &central, &full);
      const DecentralizedRun run = ex.RunDecentralized(DecentralizedPhase(s, bits), cb, 1);
      const CeilingBound bound = InformationBound(ex.env(), ex.exact(), cb);
      const PlannerResult plan = PlanDecentralized(ex.env(), cb, {run.policy}, {.restarts = 1});
      EXPECT_LE(bound.bound, ex.optimum() + 1e-12);
      EXPECT_GE(bound.bound + 1e-9, plan.objective);
      EXPECT_GE(plan.objective + 1e-12, run.objective);
      // The planner's policy is what it says it is.
      EXPECT_NEAR(Evaluate(ex.env(), ToJointPolicy(ex.env(), plan.policy)), plan.objective, 1e-9);
    }
}

TEST(Ceilings, NoCommunicationLosesAtTheFirstStep) {
  const Experiment ex(Small());
  const Codebook none = NoCommunicationCodebook(ex.env());
  const CeilingBound b = InformationBound(ex.env(), ex.exact(), std::vector<Codebook>{none, none});
  EXPECT_GT(b.loss[0], 0.0);
  EXPECT_LT(b.bound, ex.optimum());
  const Codebook full = FullInformationCodebook(ex.env());
  const CeilingBound f = InformationBound(ex.env(), ex.exact(), std::vector<Codebook>{full, full});
  EXPECT_NEAR(f.bound, ex.optimum(), 1e-12);
}

}  // namespace
}  // namespace saic
