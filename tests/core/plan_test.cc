// The plan of a run (saic/plan.h): the phases each scheme plans, in order, and their channel,
// learner rules and visit tails; one greedy extraction; the outcome and the executor's order.
#include "saic/plan.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "saic/experiment.h"
#include "saic/joint.h"
#include "saic/scheme.h"
#include "saic/streams.h"

namespace saic {
namespace {

// The plan as text: "centralized saic/b1 saic/b2* greedy_execution" (* the result).
std::string Phases(const Plan& plan) {
  std::string out;
  for (const PlannedPhase& p : plan.phases)
    out += (out.empty() ? "" : " ") + p.name + (p.result ? "*" : "");
  return out;
}

TEST(Plans, EachSchemeRunsThePhasesItNeedsInOrder) {
  const QSource learned = QSource::kLearned, exact = QSource::kExact;
  EXPECT_EQ(Phases(MakePlan(Scheme::kCentralized, learned, 2)), "centralized*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kSaic, learned, 2)), "centralized saic/b2*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kPac, learned, 1)), "centralized pac/b1*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kCic, learned, 3)), "full_information cic/b3*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kNoComm, learned, 3)), "nocomm*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kFullInformation, learned, 3)), "full_information*");
  // With Q*, SAIC's and pac's codebooks need no phase, so none runs before theirs.
  EXPECT_EQ(Phases(MakePlan(Scheme::kSaic, exact, 2)), "saic/b2*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kPac, exact, 2)), "pac/b2*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kCentralized, exact, 2)), "centralized*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kCic, exact, 2)), "full_information cic/b2*");
  EXPECT_TRUE(MakePlan(Scheme::kSaic, exact, 2).CodebooksNeedNoPhase());
  EXPECT_TRUE(MakePlan(Scheme::kNoComm, learned, 2).CodebooksNeedNoPhase());
  EXPECT_FALSE(MakePlan(Scheme::kSaic, learned, 2).CodebooksNeedNoPhase());
  EXPECT_FALSE(MakePlan(Scheme::kCic, exact, 2).CodebooksNeedNoPhase());
  EXPECT_FALSE(MakePlan(Scheme::kCentralized, exact, 2).CodebooksNeedNoPhase());
}

TEST(Plans, ARateSetTrainsTheOtherWidthsFirstThenGreedyExecution) {
  const Plan plan = MakePlan(Scheme::kSaic, QSource::kLearned, 2, {3, 1, 2, 3}, true);
  EXPECT_EQ(Phases(plan), "centralized saic/b1 saic/b3 saic/b2* greedy_execution");
  EXPECT_EQ(plan.phases.back().bits, 3);  // it starts at the widest trained B
  EXPECT_EQ(plan.phases.back().purpose, kPurposeGreedyExecution);
  EXPECT_EQ(plan.Result().bits, 2);
  EXPECT_EQ(plan.bits, 2);
  EXPECT_TRUE(plan.Has(PhaseKind::kGreedyExecution));
  // No rate set: no greedy execution, whatever is asked.
  EXPECT_EQ(Phases(MakePlan(Scheme::kPac, QSource::kLearned, 1, {}, true)), "centralized pac/b1*");
  // A scheme without B trains one phase, whatever the rate set.
  EXPECT_EQ(MakePlan(Scheme::kNoComm, QSource::kLearned, 2).bits, 0);
  EXPECT_EQ(Phases(MakePlan(Scheme::kNoComm, QSource::kLearned, 2, {1, 2, 3})), "nocomm*");
}

// A rate set of width combinations: those of one width for all ascending, then those with a
// width per sender as given (each once, the result's not again), the result last; greedy
// execution starts at the widest width of any. One width for all, as a combination of K alike
// or of one value, is that width's phase.
TEST(Plans, ARateSetOfCombinationsTrainsEachOnceThenGreedyExecution) {
  const std::vector<int> result = {2, 1, 2};
  const std::vector<std::vector<int>> rate_set = {{1, 3, 1}, {2},       {1, 1, 1},
                                                  {2, 1, 2}, {1, 3, 1}, {0, 1, 1}};
  const Plan plan = MakePlan(Scheme::kPac, QSource::kLearned, result, rate_set, true);
  EXPECT_EQ(Phases(plan),
            "centralized pac/b1 pac/b2 pac/b1-3-1 pac/b0-1-1 pac/b2-1-2* greedy_execution");
  EXPECT_EQ(plan.bits, 2);
  EXPECT_EQ(plan.widths, result);
  EXPECT_EQ(plan.phases.back().bits, 3);
  EXPECT_EQ(plan.phases[3].widths, (std::vector<int>{1, 3, 1}));
  EXPECT_EQ(plan.phases[3].channel.budget, 3);
  EXPECT_TRUE(plan.phases[2].widths.empty());
  // The same rate set of one width each is the plan of ARateSetTrains... bit for bit.
  const std::vector<int> two = {2};
  const std::vector<std::vector<int>> widths = {{3}, {1}, {2}, {3, 3, 3}};
  const Plan even = MakePlan(Scheme::kSaic, QSource::kLearned, two, widths, true);
  const Plan old = MakePlan(Scheme::kSaic, QSource::kLearned, 2, {3, 1, 2, 3}, true);
  EXPECT_EQ(Phases(even), Phases(old));
  for (std::size_t k = 0; k < even.phases.size(); ++k)
    EXPECT_EQ(even.phases[k].purpose, old.phases[k].purpose);
  // A scheme without B: one phase, no greedy execution.
  EXPECT_EQ(Phases(MakePlan(Scheme::kNoComm, QSource::kLearned, result, rate_set, true)),
            "nocomm*");
}

// Widths per sender: one decentralized phase named (and seeded) by them, over a channel of the
// largest; all alike, or a scheme without B, is the plan of one width, bit for bit.
TEST(Plans, AWidthPerSenderIsOnePhaseNamedByTheWidths) {
  const std::vector<int> uneven = {0, 2}, alike = {2, 2};
  const Plan plan = MakePlan(Scheme::kSaic, QSource::kLearned, uneven);
  EXPECT_EQ(Phases(plan), "centralized saic/b0-2*");
  EXPECT_EQ(plan.bits, 2);
  EXPECT_EQ(plan.widths, uneven);
  EXPECT_EQ(plan.Result().widths, uneven);
  EXPECT_EQ(plan.Result().channel.budget, 2);
  EXPECT_EQ(WidthsOf(plan.Result(), 2), uneven);
  std::set<std::uint64_t> purposes = {plan.Result().purpose};
  for (int b = 1; b <= 2; ++b) purposes.insert(DecentralizedPhase(Scheme::kSaic, b).purpose);
  for (const std::vector<int>& w : {std::vector<int>{2, 0}, std::vector<int>{1, 2}})
    purposes.insert(DecentralizedPhase(Scheme::kSaic, w).purpose);
  EXPECT_EQ(purposes.size(), 5u);  // streams of their own
  for (Scheme s : {Scheme::kSaic, Scheme::kPac, Scheme::kCic, Scheme::kNoComm}) {
    const Plan a = MakePlan(s, QSource::kLearned, alike), b = MakePlan(s, QSource::kLearned, 2);
    EXPECT_EQ(Phases(a), Phases(b));
    EXPECT_EQ(a.Result().purpose, b.Result().purpose);
    EXPECT_TRUE(a.widths.empty());
  }
  EXPECT_EQ(Phases(MakePlan(Scheme::kNoComm, QSource::kLearned, uneven)), "nocomm*");
  EXPECT_EQ(WidthsOf(DecentralizedPhase(Scheme::kNoComm, 0), 3), (std::vector<int>{1, 1, 1}));
}

TEST(Plans, PhasesRunOverTheLabsChannel) {
  EXPECT_EQ(DecentralizedPhase(Scheme::kSaic, 3).channel.budget, 3);  // B = C
  EXPECT_EQ(DecentralizedPhase(Scheme::kNoComm, 3).channel.budget, 0);
  EXPECT_EQ(DecentralizedPhase(Scheme::kNoComm, 3).bits, 0);
  EXPECT_EQ(FullInformationPhase().channel.budget, kPerfectChannelBudget);
  for (const PlannedPhase& p :
       {CentralizedPhase(), FullInformationPhase(), DecentralizedPhase(Scheme::kCic, 2),
        GreedyExecutionPhase(Scheme::kCic, 2)})
    EXPECT_EQ(p.channel.erasure + p.channel.flip, 0.0) << p.name;
}

TEST(Plans, LearnerRulesAndVisitTailsByPhaseKind) {
  ExperimentParams p;
  p.centralized.alpha = 0.1;
  p.full_information.alpha = 0.2;
  p.decentralized.alpha = 0.3;
  p.empirical_tail_fraction = 0.25;
  p.cic_tail_fraction = 0.5;
  EXPECT_EQ(LearnerOf(p, PhaseKind::kCentralized).alpha, 0.1);
  EXPECT_EQ(LearnerOf(p, PhaseKind::kFullInformation).alpha, 0.2);
  EXPECT_EQ(LearnerOf(p, PhaseKind::kDecentralized).alpha, 0.3);
  EXPECT_EQ(LearnerOf(p, PhaseKind::kGreedyExecution).alpha, 0.3);
  EXPECT_EQ(VisitTailOf(p, PhaseKind::kCentralized), 0.25);
  EXPECT_EQ(VisitTailOf(p, PhaseKind::kFullInformation), 0.5);
  EXPECT_EQ(VisitTailOf(p, PhaseKind::kDecentralized), 0.5);
}

TEST(GreedyExtraction, FromATableOrItsValuesTheSamePolicyAndTiesFromTheAgentsStream) {
  LearnerParams rules;
  TabularQ table(200, 5, rules, 1);
  std::vector<double> q(1000, 0.0);  // every row a five-way tie
  for (int x = 0; x < 50; ++x) q[static_cast<std::size_t>(x) * 5 + (x % 5)] = 1.0;  // some not
  table.set_q_values(q);
  const auto a = GreedyPolicyOf(table, 7, kPurposeCentralized, 0);
  EXPECT_EQ(a, GreedyPolicyOf(q, 5, rules, 7, kPurposeCentralized, 0));
  for (int x = 0; x < 50; ++x) EXPECT_EQ(a[static_cast<std::size_t>(x)], x % 5);
  // Ties come from the stream (seed, purpose, kRoleExtract + agent, 0): another agent, seed or
  // purpose draws other ties.
  EXPECT_NE(a, GreedyPolicyOf(table, 7, kPurposeCentralized, 1));
  EXPECT_NE(a, GreedyPolicyOf(table, 8, kPurposeCentralized, 0));
  EXPECT_NE(a, GreedyPolicyOf(table, 7, kPurposeFullInformation, 0));
  Rng extract = Rng::Stream(7, kPurposeCentralized, kRoleExtract, 0);
  EXPECT_EQ(a, table.GreedyPolicy(extract));
  // The lowest-index rule draws nothing.
  rules.ties = TieBreak::kLowestIndex;
  const auto low = GreedyPolicyOf(q, 5, rules, 7, kPurposeCentralized, 0);
  for (int x = 50; x < 200; ++x) EXPECT_EQ(low[static_cast<std::size_t>(x)], 0);
}

ExperimentParams Small() {
  ExperimentParams p;
  p.environment.grid = 3;
  p.environment.goal = 5;
  p.episodes = 3000;
  p.lanes = 4;
  p.centralized.alpha = 1.0;
  p.decentralized.exploration = Exploration::kEpsilonGreedy;
  p.full_information = p.decentralized;
  return p;
}

// Records the calls Execute makes, running the phases in this process.
class Recorder : public PlanExecutor {
 public:
  Recorder(const Experiment& ex, std::uint64_t seed) : ex_(ex), seed_(seed) {}
  void Codebooks(const PlannedPhase& phase, std::span<const Codebook> codebooks,
                 std::span<const std::vector<double>> values) override {
    calls.push_back("codebooks " + phase.name);
    const std::vector<int> widths = WidthsOf(phase, ex_.env().agents());
    for (std::size_t i = 0; i < codebooks.size(); ++i)
      EXPECT_EQ(codebooks[i].bits, phase.widths.empty() ? phase.bits : widths[i]);
    values_size = values[0].size();
  }
  void Begin() override { calls.push_back("begin"); }
  CentralizedRun RunCentralized(const PlannedPhase& phase) override {
    calls.push_back("run " + phase.name);
    return (phase.agents == kNumAgents ? ex_.codebook_task() : ex_).RunCentralized(seed_);
  }
  DecentralizedRun RunFullInformation(const PlannedPhase& phase) override {
    calls.push_back("run " + phase.name);
    return (phase.agents == kNumAgents ? ex_.codebook_task() : ex_).RunFullInformation(seed_);
  }
  DecentralizedRun RunDecentralized(const PlannedPhase& phase,
                                    std::span<const Codebook> codebooks) override {
    calls.push_back("run " + phase.name);
    return ex_.RunDecentralized(phase, codebooks, seed_);
  }
  void RunGreedyExecution(const PlannedPhase& phase) override {
    calls.push_back("run " + phase.name);
  }
  void ResultReady(const Plan& plan, const PlanRuns& runs) override {
    calls.push_back("result");
    outcome = OutcomeOf(plan, runs);
  }
  std::vector<std::string> calls;
  std::size_t values_size = 0;
  Outcome outcome;

 private:
  const Experiment& ex_;
  std::uint64_t seed_;
};

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

TEST(Execute, CodebooksWhenTheirInputsExistThePhasesInOrderTheResultBeforeGreedyExecution) {
  const Experiment ex(Small());
  {
    Recorder r(ex, 3);
    const Plan plan = MakePlan(Scheme::kSaic, ex.params(), 2, {1, 2}, true);
    Execute(plan, ex, r);
    EXPECT_EQ(Join(r.calls),
              "begin, run centralized, codebooks saic/b1, run saic/b1, codebooks saic/b2, run "
              "saic/b2, result, run greedy_execution");
    EXPECT_EQ(r.values_size, 9u);  // V*(o) per cell, written beside SAIC's codebooks
  }
  {
    ExperimentParams p = Small();
    p.q_source = QSource::kExact;
    const Experiment exact(p);
    Recorder r(exact, 3);
    Execute(MakePlan(Scheme::kPac, exact.params(), 2, {1, 2}, true), exact, r);
    EXPECT_EQ(Join(r.calls),
              "codebooks pac/b1, codebooks pac/b2, begin, run pac/b1, run pac/b2, result, run "
              "greedy_execution");
  }
  {
    Recorder r(ex, 3);
    Execute(MakePlan(Scheme::kCic, ex.params(), 1), ex, r);
    EXPECT_EQ(Join(r.calls), "begin, run full_information, codebooks cic/b1, run cic/b1, result");
    EXPECT_EQ(r.values_size, 0u);  // Lloyd-Max is made from visits, not from values
  }
  {
    Recorder r(ex, 3);
    Execute(MakePlan(Scheme::kFullInformation, ex.params(), 1), ex, r);
    EXPECT_EQ(Join(r.calls), "begin, run full_information, result");
  }
}

TEST(Execute, TheOutcomeIsTheResultPhasesWithEveryPhaseItNeededCounted) {
  const Experiment ex(Small());
  const std::uint64_t seed = 5;
  const CentralizedRun central = ex.RunCentralized(seed);
  const auto codebooks = ex.Codebooks(Scheme::kPac, 1, &central, nullptr);
  const DecentralizedRun pac =
      ex.RunDecentralized(DecentralizedPhase(Scheme::kPac, 1), codebooks, seed);
  Recorder r(ex, seed);
  const Plan plan = MakePlan(Scheme::kPac, ex.params(), 1);
  const PlanRuns runs = Execute(plan, ex, r);
  // The plan executed is the phases run by hand, bit for bit.
  ASSERT_TRUE(runs.centralized.has_value());
  EXPECT_EQ(runs.centralized->q, central.q);
  ASSERT_EQ(runs.decentralized.count("pac/b1"), 1u);
  EXPECT_EQ(runs.decentralized.at("pac/b1").q, pac.q);
  EXPECT_EQ(r.outcome.objective, pac.objective);
  EXPECT_EQ(r.outcome.lane_steps, central.record.lane_steps + pac.record.lane_steps);
  ASSERT_TRUE(r.outcome.training_return.has_value());
  EXPECT_EQ(*r.outcome.training_return, TrainingReturn(pac.record));
  // The centralized scheme's outcome is its own phase's, with nothing else counted.
  const Plan c = MakePlan(Scheme::kCentralized, ex.params(), 1);
  const Outcome o = OutcomeOf(c, &central, nullptr, nullptr);
  EXPECT_EQ(o.objective, central.objective);
  EXPECT_EQ(o.lane_steps, central.record.lane_steps);
  // A phase that kept no returns (a DDS one) has no training figure.
  CentralizedRun bare = central;
  bare.record.returns.clear();
  EXPECT_FALSE(OutcomeOf(c, &bare, nullptr, nullptr).training_return.has_value());
}

// An executed plan with a silent sender and one of 2 bits: agent 1's codebook is no
// communication's, agent 2's SAIC's at 2 bits; what each receives follows; the objective is the
// result's exact value, by the two-agent walk and by the K-agent evaluator alike.
TEST(Execute, AWidthPerSenderGivesEachSenderItsCodebook) {
  const Experiment ex(Small());
  const std::vector<int> widths = {0, 2};
  Recorder r(ex, 7);
  const PlanRuns runs = Execute(MakePlan(Scheme::kSaic, QSource::kLearned, widths), ex, r);
  EXPECT_EQ(Join(r.calls), "begin, run centralized, codebooks saic/b0-2, run saic/b0-2, result");
  ASSERT_EQ(runs.decentralized.count("saic/b0-2"), 1u);
  const DecentralizedRun& run = runs.decentralized.at("saic/b0-2");
  EXPECT_EQ(run.codebooks[0].bits, 0);
  EXPECT_EQ(run.codebooks[0].NumUsed(), 1);
  EXPECT_EQ(run.codebooks[1].bits, 2);
  EXPECT_EQ(run.codebooks[1].code,
            ex.Codebooks(Scheme::kSaic, 2, &*runs.centralized, nullptr)[1].code);
  EXPECT_EQ(run.received_codes, (std::vector<int>{4, 1}));
  EXPECT_EQ(run.policy.action[0].size(), 9u * 4u);
  EXPECT_EQ(run.policy.action[1].size(), 9u * 1u);
  EXPECT_NEAR(run.objective,
              EvaluateDecentralized(ex.env(), run.policy.codebook, run.policy.action), 1e-12);
  EXPECT_EQ(r.outcome.objective, run.objective);
  EXPECT_LE(run.objective, ex.optimum() * (1 + 1e-12));
}

// ESAIC's shortcut (codebook { from_agents: 2 }): with three agents, the phases that only make
// codebooks are the 2-agent task's very phases, every agent's codebook is the 2-agent run's
// first agent's, bit for bit, and the result is the three agents' own phase.
TEST(Execute, TheShortcutMakesTheCodebooksInTheTwoAgentTask) {
  ExperimentParams p = Small();
  p.environment.agents = 3;
  p.codebook_from_agents = 2;
  const Experiment ex(p);
  ASSERT_TRUE(ex.shortcut());
  EXPECT_EQ(ex.codebook_task().env().agents(), 2);
  EXPECT_EQ(Phases(MakePlan(Scheme::kPac, ex.params(), 1)), "centralized (2 agents) pac/b1*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kCic, ex.params(), 1)), "full_information (2 agents) cic/b1*");
  EXPECT_EQ(Phases(MakePlan(Scheme::kCentralized, ex.params(), 1)), "centralized*");
  EXPECT_EQ(MakePlan(Scheme::kPac, ex.params(), 1).phases[0].agents, 2);
  ExperimentParams two = Small();
  two.codebook_from_agents = 2;  // with two agents: nothing to shorten
  EXPECT_EQ(Phases(MakePlan(Scheme::kPac, two, 1)), "centralized pac/b1*");
  EXPECT_FALSE(Experiment(two).shortcut());

  const std::uint64_t seed = 4;
  for (Scheme s : {Scheme::kPac, Scheme::kSaic, Scheme::kCic}) {
    Recorder r(ex, seed);
    const PlanRuns runs = Execute(MakePlan(s, ex.params(), 1), ex, r);
    const Experiment pair(Small());
    const CentralizedRun central = pair.RunCentralized(seed);
    const DecentralizedRun full = pair.RunFullInformation(seed);
    const std::vector<Codebook> want = pair.Codebooks(s, 1, &central, &full);
    const DecentralizedRun& run = runs.decentralized.at(SchemeName(s) + "/b1");
    ASSERT_EQ(run.codebooks.size(), 3u);
    for (const Codebook& cb : run.codebooks) EXPECT_EQ(cb.code, want[0].code) << SchemeName(s);
    EXPECT_EQ(run.record.visits.size(), 3u);
    EXPECT_NEAR(run.objective,
                EvaluateDecentralized(ex.env(), run.policy.codebook, run.policy.action), 1e-12);
    const std::int64_t phase1 =
        s == Scheme::kCic ? full.record.lane_steps : central.record.lane_steps;
    EXPECT_EQ(r.outcome.lane_steps, phase1 + run.record.lane_steps);
  }
}

TEST(Execute, TrainingReturnIsTheMeanOfTheLastFifteenPercent) {
  PhaseRecord rec;
  rec.returns.assign(100, 0.0f);
  for (int e = 85; e < 100; ++e) rec.returns[static_cast<std::size_t>(e)] = 2.0f;
  rec.returns[84] = 100.0f;  // just before the tail
  EXPECT_DOUBLE_EQ(TrainingReturn(rec), 2.0);
}

}  // namespace
}  // namespace saic
