// Tests of moves that slip (rendezvous-spec.md section 7; environment.h): the law of a slip, that
// p = 0 draws nothing, exact evaluation of the Markov chain a slip makes (the sparse LU solve)
// against an independent Bellman iteration and against Monte Carlo, value iteration with slip
// against the exact value of its own greedy policy, slip over an impaired channel, the
// ceilings, the runner drawing the slips from a stream of their own, and the slip preset's
// learners against the planner on pac's codebooks.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/grid_cases.h"
#include "saic/ceilings.h"
#include "saic/channel_model.h"
#include "saic/codebook.h"
#include "saic/environment.h"
#include "saic/evaluation.h"
#include "saic/experiment.h"
#include "saic/files.h"
#include "saic/joint.h"
#include "saic/plan.h"
#include "saic/rng.h"
#include "saic/streams.h"

namespace saic {
namespace {

using test_util::Params;

EnvironmentParams SlipParams(int grid, int goal, double slip) {
  EnvironmentParams p = Params(grid, goal);
  p.slip = slip;
  p.step_cap = 0;
  return p;
}

// Grid dynamics written out here, independently of Rendezvous::NextCell (0-based cells).
int Move(int n, int cell, int action) {
  int x = cell % n, y = cell / n;
  if (action == 0) x = std::min(x + 1, n - 1);
  if (action == 1) x = std::max(x - 1, 0);
  if (action == 2) y = std::min(y + 1, n - 1);
  if (action == 3) y = std::max(y - 1, 0);
  return x + n * y;
}

// V^pi by iterating the Bellman equation of the slipping dynamics, written out from the spec:
// each agent's move is the chosen one with probability 1 - p + p/5 and each other one with p/5.
std::vector<double> SlipBellman(const EnvironmentParams& p, const std::vector<int>& joint,
                                int iterations) {
  const int n = p.grid, cells = n * n, goal = p.goal - 1;
  std::vector<double> v(static_cast<std::size_t>(cells) * cells, 0.0), next_v = v;
  const auto prob = [&](int chosen, int actual) {
    return (chosen == actual ? 1.0 - p.slip : 0.0) + p.slip / 5.0;
  };
  for (int it = 0; it < iterations; ++it) {
    for (int a = 0; a < cells; ++a)
      for (int b = 0; b < cells; ++b) {
        const int s = a * cells + b;
        if (a == goal || b == goal) continue;
        double value = 0.0;
        for (int x = 0; x < 5; ++x)
          for (int y = 0; y < 5; ++y) {
            const double w = prob(joint[s] / 5, x) * prob(joint[s] % 5, y);
            const int na = Move(n, a, x), nb = Move(n, b, y);
            const int arrived = (na == goal) + (nb == goal);
            if (arrived == 2)
              value += w * p.reward_both;
            else if (arrived == 1)
              value += w * p.reward_one;
            else
              value += w * p.gamma * v[static_cast<std::size_t>(na) * cells + nb];
          }
        next_v[s] = value;
      }
    v.swap(next_v);
  }
  return v;
}

// (Both for any number of agents: env.num_joint_actions() joint actions.)
JointPolicy RandomJointPolicy(const Rendezvous& env, Rng& rng) {
  JointPolicy jp;
  jp.joint_action.resize(static_cast<std::size_t>(env.num_joint_states()));
  const auto actions = static_cast<std::uint32_t>(env.num_joint_actions());
  for (int& a : jp.joint_action) a = static_cast<int>(rng.Below(actions));
  return jp;
}

JointPolicy GreedyOf(const Rendezvous& env, const ValueIterationResult& vi) {
  JointPolicy jp;
  jp.joint_action.resize(static_cast<std::size_t>(env.num_joint_states()));
  const int actions = env.num_joint_actions();
  for (int s = 0; s < env.num_joint_states(); ++s) {
    const double* q = &vi.q[static_cast<std::size_t>(s) * static_cast<std::size_t>(actions)];
    jp.joint_action[s] = static_cast<int>(std::max_element(q, q + actions) - q);
  }
  return jp;
}

struct Estimate {
  double mean = 0.0, se = 0.0;
};

// Monte Carlo episodes of at most 400 steps: carry(s, slips) gives the actions carried out in
// state s, its slips drawn from `slips` (Rendezvous::Slip); the starts from Rng(seed), the slips
// from Rng(seed + 1).
template <class Carry>
Estimate Episodes(const Rendezvous& env, int episodes, std::uint64_t seed, Carry carry) {
  Rng start(seed), slips(seed + 1);
  double sum = 0.0, sum2 = 0.0;
  for (int e = 0; e < episodes; ++e) {
    JointState s = env.Reset(start);
    double ret = 0.0, discount = 1.0;
    for (int t = 0; t < 400; ++t) {
      const StepResult r = env.Step(s, carry(s, slips));
      ret += discount * r.reward;
      discount *= env.gamma();
      if (r.terminated) break;
    }
    sum += ret;
    sum2 += ret * ret;
  }
  Estimate est;
  est.mean = sum / episodes;
  est.se = std::sqrt(std::max(0.0, sum2 / episodes - est.mean * est.mean) / episodes);
  return est;
}

// Monte Carlo episodes of a two-agent joint policy.
Estimate MonteCarlo(const Rendezvous& env, const JointPolicy& jp, int episodes,
                    std::uint64_t seed) {
  return Episodes(env, episodes, seed, [&](const JointState& s, Rng& slips) {
    const int a = jp.joint_action[env.JointIndex(s.cell[0], s.cell[1])];
    return PerAgent{env.Slip(JointActionOf(a, 0), slips), env.Slip(JointActionOf(a, 1), slips)};
  });
}

TEST(Slip, ProbabilitiesAreALawWithTheChosenActionFavoured) {
  const Rendezvous env(SlipParams(4, 6, 0.3));
  for (int chosen = 0; chosen < kNumActions; ++chosen) {
    double sum = 0.0;
    for (int actual = 0; actual < kNumActions; ++actual) {
      const double q = env.SlipProbability(chosen, actual);
      EXPECT_DOUBLE_EQ(q, actual == chosen ? 0.7 + 0.06 : 0.06);
      sum += q;
    }
    EXPECT_DOUBLE_EQ(sum, 1.0);
  }
  EXPECT_DOUBLE_EQ(Rendezvous(SlipParams(4, 6, 0.0)).SlipProbability(2, 2), 1.0);
  EXPECT_DOUBLE_EQ(Rendezvous(SlipParams(4, 6, 0.0)).SlipProbability(2, 3), 0.0);
}

TEST(Slip, NoSlipDrawsNothingAndASlipDrawsFromTheLaw) {
  const Rendezvous still(SlipParams(4, 6, 0.0));
  Rng rng(7), copy(7);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(still.Slip(k % kNumActions, rng), k % kNumActions);
  EXPECT_EQ(rng.Next(), copy.Next()) << "p = 0 drew from the stream";

  const Rendezvous env(SlipParams(4, 6, 0.3));
  const int draws = 200000;
  std::array<int, kNumActions> count{};
  for (int k = 0; k < draws; ++k) ++count[env.Slip(3, rng)];
  for (int a = 0; a < kNumActions; ++a) {
    const double q = env.SlipProbability(3, a);
    const double se = std::sqrt(q * (1 - q) / draws);
    EXPECT_NEAR(count[a] / static_cast<double>(draws), q, 5 * se) << "action " << a;
  }
}

TEST(Slip, ValidateRefusesAProbabilityOutsideTheUnitInterval) {
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    EnvironmentParams p = Params(4, 6);
    p.slip = bad;
    EXPECT_THROW(Validate(p), InputError) << bad;
  }
  EnvironmentParams p = Params(4, 6);
  p.slip = 1.0;
  EXPECT_NO_THROW(Validate(p));
}

TEST(SlipEvaluation, SparseSolveAgreesWithBellmanIteration) {
  struct Case {
    int grid, goal;
    double slip;
  };
  for (const Case& c :
       {Case{2, 1, 0.5}, Case{3, 5, 0.05}, Case{4, 6, 0.3}, Case{5, 13, 1.0}, Case{5, 2, 0.1}}) {
    const Rendezvous env(SlipParams(c.grid, c.goal, c.slip));
    Rng rng(300 + static_cast<std::uint64_t>(c.grid));
    for (int trial = 0; trial < 3; ++trial) {
      const JointPolicy jp = RandomJointPolicy(env, rng);
      std::vector<double> v;
      const double j = EvaluateLinear(env, jp, &v);
      const std::vector<double> bellman = SlipBellman(env.params(), jp.joint_action, 3000);
      ASSERT_EQ(v.size(), bellman.size());
      for (std::size_t s = 0; s < v.size(); ++s)
        ASSERT_NEAR(v[s], bellman[s], 1e-9)
            << "grid " << c.grid << " p " << c.slip << " state " << s;
      EXPECT_NEAR(AverageOverStart(env, bellman), j, 1e-9);
      // Gauss-Seidel (what Evaluate takes when moves slip) within its bound of the LU solve.
      std::vector<double> v_gs;
      EXPECT_NEAR(EvaluateLinear(env, jp, &v_gs, Solver::kGaussSeidel), j, kGaussSeidelTolerance);
      for (std::size_t s = 0; s < v.size(); ++s)
        ASSERT_NEAR(v_gs[s], v[s], kGaussSeidelTolerance) << "state " << s;
      EXPECT_EQ(Evaluate(env, jp), EvaluateLinear(env, jp, nullptr, Solver::kGaussSeidel));
    }
  }
}

TEST(SlipEvaluation, MatchesMonteCarlo) {
  const Rendezvous env(SlipParams(5, 13, 0.1));
  const ValueIterationResult vi = ValueIteration(env);
  Rng rng(11);
  const std::vector<JointPolicy> policies = {GreedyOf(env, vi), RandomJointPolicy(env, rng)};
  for (std::size_t k = 0; k < policies.size(); ++k) {
    const double exact = Evaluate(env, policies[k]);
    const Estimate mc = MonteCarlo(env, policies[k], 60000, 20 + k);
    EXPECT_NEAR(mc.mean, exact, 4 * mc.se)
        << "policy " << k << ": exact " << exact << ", MC " << mc.mean << " +- " << mc.se;
    EXPECT_LT(mc.se, 0.03);
  }
  // Slip matters here, so the agreement is not the deterministic one in disguise.
  const Rendezvous still(SlipParams(5, 13, 0.0));
  EXPECT_GT(Evaluate(still, policies[0]), Evaluate(env, policies[0]) + 0.1);
}

// The discounted occupancy d(s) = sum_t gamma^t P(s_t = s) weighs each state's expected reward
// to J: J^pi = sum_s d(s) E[r | s, pi(s)], the rewards from the spec's law written out here.
TEST(SlipEvaluation, OccupancyWeighsTheRewardsToJ) {
  for (double slip : {0.0, 0.1}) {
    const EnvironmentParams p = SlipParams(4, 6, slip);
    const Rendezvous env(p);
    Rng rng(5);
    for (const JointPolicy& jp :
         {GreedyOf(env, ValueIteration(env)), RandomJointPolicy(env, rng)}) {
      const std::vector<double> d = Occupancy(env, jp);
      const int cells = p.grid * p.grid, goal = p.goal - 1;
      double j = 0.0;
      for (int s = 0; s < cells * cells; ++s) {
        const int a0 = s / cells, a1 = s % cells;
        if (a0 == goal || a1 == goal) {
          EXPECT_EQ(d[s], 0.0);
          continue;
        }
        for (int x = 0; x < 5; ++x)
          for (int y = 0; y < 5; ++y) {
            const double w = ((x == jp.joint_action[s] / 5 ? 1.0 - slip : 0.0) + slip / 5) *
                             ((y == jp.joint_action[s] % 5 ? 1.0 - slip : 0.0) + slip / 5);
            const int arrived = (Move(p.grid, a0, x) == goal) + (Move(p.grid, a1, y) == goal);
            j += d[s] * w * (arrived == 2 ? p.reward_both : arrived == 1 ? p.reward_one : 0.0);
          }
      }
      EXPECT_NEAR(j, EvaluateLinear(env, jp), 1e-9) << "slip " << slip;
    }
  }
}

TEST(SlipValueIteration, ItsGreedyPolicyIsWorthItsOptimum) {
  for (double p : {0.05, 0.1, 0.2, 1.0}) {
    const Rendezvous env(SlipParams(5, 13, p));
    const ValueIterationResult vi = ValueIteration(env);
    std::vector<double> v;
    EXPECT_NEAR(EvaluateLinear(env, GreedyOf(env, vi), &v), vi.optimum, 1e-9) << "p " << p;
    for (std::size_t s = 0; s < v.size(); ++s) ASSERT_NEAR(v[s], vi.v[s], 1e-9) << "state " << s;
    Rng rng(5);
    for (int trial = 0; trial < 3; ++trial)
      EXPECT_LE(Evaluate(env, RandomJointPolicy(env, rng)), vi.optimum + 1e-12);
  }
}

TEST(SlipValueIteration, OptimumFallsWithTheSlipAndMeetsTheDeterministicOneAtZero) {
  for (const auto& [grid, goal] : {std::pair{4, 6}, std::pair{5, 13}, std::pair{8, 22}}) {
    const double exact = ValueIteration(Rendezvous(SlipParams(grid, goal, 0.0))).optimum;
    // A slip too small to matter goes through the slip's own iteration.
    EXPECT_NEAR(ValueIteration(Rendezvous(SlipParams(grid, goal, 1e-13))).optimum, exact, 1e-9);
    double before = exact;
    for (double p : {0.02, 0.05, 0.1, 0.2, 0.5}) {
      const double j = ValueIteration(Rendezvous(SlipParams(grid, goal, p))).optimum;
      EXPECT_LT(j, before) << "grid " << grid << " p " << p;
      before = j;
    }
  }
}

TEST(SlipValueIteration, WithEverythingSlippingNoChoiceMatters) {
  const Rendezvous env(SlipParams(4, 6, 1.0));
  const ValueIterationResult vi = ValueIteration(env);
  Rng rng(9);
  for (int trial = 0; trial < 3; ++trial)
    EXPECT_NEAR(Evaluate(env, RandomJointPolicy(env, rng)), vi.optimum, 1e-9);
}

// A random decentralized policy on a 2-bit codebook (the cell modulo 4) for each agent.
DecentralizedPolicy RandomDecentralized(const Rendezvous& env, Rng& rng) {
  DecentralizedPolicy dp;
  for (int i = 0; i < kNumAgents; ++i) {
    dp.codebook[i].bits = 2;
    dp.codebook[i].code.resize(static_cast<std::size_t>(env.num_cells()));
    for (int c = 0; c < env.num_cells(); ++c) dp.codebook[i].code[c] = (c * (i + 1)) % 4;
  }
  for (int i = 0; i < kNumAgents; ++i) {
    dp.action[i].resize(static_cast<std::size_t>(env.num_cells()) * 4);
    for (int& a : dp.action[i]) a = static_cast<int>(rng.Below(kNumActions));
  }
  return dp;
}

TEST(SlipImpaired, ExactOverTheChannelMatchesMonteCarlo) {
  const Rendezvous env(SlipParams(4, 6, 0.15));
  ChannelParams ch;
  ch.budget = 2;
  ch.erasure = 0.2;
  ch.flip = 0.1;
  ChannelModel model(ch);
  Rng rng(4);
  const DecentralizedPolicy dp = RandomDecentralized(env, rng);
  const double exact = EvaluateImpaired(env, dp, ch);
  // Over a clean channel it is the joint policy's value under slip.
  ChannelParams clean;
  clean.budget = 2;
  EXPECT_NEAR(EvaluateImpaired(env, dp, clean), Evaluate(env, ToJointPolicy(env, dp)), 1e-9);

  std::array<Rng, kNumAgents> wire = {Rng(43), Rng(44)};
  const Estimate mc = Episodes(env, 60000, 41, [&](const JointState& s, Rng& slips) {
    PerAgent carried{};
    for (int i = 0; i < kNumAgents; ++i) {
      const int j = 1 - i;
      const Delivery d = model.Carry(dp.codebook[j].Encode(s.cell[j]), 2, wire[j]);
      carried[i] = env.Slip(dp.action[i][static_cast<std::size_t>(s.cell[i]) * 4 + d.code], slips);
    }
    return carried;
  });
  EXPECT_NEAR(mc.mean, exact, 4 * mc.se)
      << "exact " << exact << ", MC " << mc.mean << " +- " << mc.se;
  // Both the slip and the channel matter here (for a random policy either may help).
  EXPECT_GT(std::abs(EvaluateImpaired(Rendezvous(SlipParams(4, 6, 0.0)), dp, ch) - exact), 0.05);
  EXPECT_GT(std::abs(EvaluateImpaired(env, dp, clean) - exact), 0.05);
}

ExperimentParams SmallSlipTask(double slip) {
  ExperimentParams p;
  p.environment.grid = 4;
  p.environment.goal = 6;
  p.environment.slip = slip;
  p.episodes = 6000;
  p.lanes = 4;
  p.centralized.alpha = 0.5;
  p.bits = p.budget = 1;
  return p;
}

TEST(SlipTraining, SlipsComeFromTheirOwnStreamAndZeroChangesNothing) {
  const Experiment plain(SmallSlipTask(0.0));
  ExperimentParams zero = SmallSlipTask(0.0);
  zero.environment.slip = 0.0;
  const CentralizedRun a = plain.RunCentralized(3);
  const CentralizedRun b = Experiment(zero).RunCentralized(3);
  EXPECT_EQ(a.q, b.q);

  const Experiment slipping(SmallSlipTask(0.1));
  const CentralizedRun c = slipping.RunCentralized(3);
  const CentralizedRun d = slipping.RunCentralized(3);
  EXPECT_EQ(c.q, d.q) << "one seed, one run";
  EXPECT_NE(a.q, c.q) << "slip changed nothing";
  // What the runner learned is judged against the slipping task's own optimum.
  EXPECT_LE(c.objective, slipping.optimum() + 1e-12);
  EXPECT_LT(slipping.optimum(), plain.optimum());
}

TEST(SlipCeilings, BoundAbovePlannerAboveLearned) {
  const Experiment ex(SmallSlipTask(0.1));
  const CentralizedRun central = ex.RunCentralized(2);
  const auto cb = ex.Codebooks(Scheme::kSaic, 1, &central, nullptr);
  const DecentralizedRun run = ex.RunDecentralized(DecentralizedPhase(Scheme::kSaic, 1), cb, 2);
  const double bound = InformationBound(ex.env(), ex.exact(), cb).bound;
  PlannerOptions po;
  po.restarts = 0;
  po.max_evaluations = 400;
  const PlannerResult plan = PlanDecentralized(ex.env(), cb, {run.policy}, po);
  EXPECT_LE(plan.evaluations, 400 + 1);
  EXPECT_GE(plan.objective, run.objective - 1e-12);
  EXPECT_NEAR(plan.objective, Evaluate(ex.env(), ToJointPolicy(ex.env(), plan.policy)), 1e-12);
  EXPECT_LE(plan.objective, bound + 1e-12);
  EXPECT_LE(bound, ex.optimum() + 1e-12);
}

// Three agents whose moves slip (4 x 4, goal 6, p = 0.1: 4096 joint states x 125 joint actions;
// their occupancy is tested in evaluation_test.cc).
EnvironmentParams TeamParams(double slip) {
  EnvironmentParams p = SlipParams(4, 6, slip);
  p.agents = 3;
  return p;
}

// Q^pi of Q*'s greedy policy is Q* (both with the slips), and a random policy's Q^pi at its own
// action is its V^pi; the slips matter (Q^pi without them differs).
TEST(SlipTeam, PolicyQOfThreeAgents) {
  const Rendezvous env(TeamParams(0.1));
  const int actions = env.num_joint_actions();
  const ValueIterationResult vi = ValueIteration(env);
  const std::vector<double> q = PolicyQ(env, GreedyOf(env, vi));
  ASSERT_EQ(q.size(), vi.q.size());
  for (std::size_t k = 0; k < q.size(); ++k) ASSERT_NEAR(q[k], vi.q[k], 1e-9) << k;
  Rng rng(5);
  const JointPolicy random = RandomJointPolicy(env, rng);
  std::vector<double> v;
  EvaluateJoint(env, random.joint_action, &v);
  const std::vector<double> qr = PolicyQ(env, random);
  const std::vector<double> still = PolicyQ(Rendezvous(TeamParams(0.0)), random);
  PerAgent cells{};
  int checked = 0;
  double moved = 0.0;
  for (int s = 0; s < env.num_joint_states(); ++s) {
    env.CellsOf(s, cells);
    if (env.AnyOnGoal(cells)) continue;
    const std::size_t at = static_cast<std::size_t>(s) * static_cast<std::size_t>(actions) +
                           static_cast<std::size_t>(random.joint_action[s]);
    ASSERT_NEAR(qr[at], v[s], 1e-9) << "state " << s;
    moved = std::max(moved, std::abs(qr[at] - still[at]));
    ++checked;
  }
  EXPECT_GT(checked, 3000);
  EXPECT_GT(moved, 0.01);
}

// Exact evaluation of three slipping agents against Monte Carlo episodes (Rendezvous::Slip and
// Step), for Q*'s greedy policy and a random one; and the slips matter here.
TEST(SlipTeam, ThreeAgentsMatchMonteCarlo) {
  const Rendezvous env(TeamParams(0.1));
  Rng rng(11);
  const std::vector<JointPolicy> policies = {GreedyOf(env, ValueIteration(env)),
                                             RandomJointPolicy(env, rng)};
  for (std::size_t k = 0; k < policies.size(); ++k) {
    const double exact = EvaluateJoint(env, policies[k].joint_action);
    const Estimate mc = Episodes(env, 40000, 30 + 2 * k, [&](const JointState& s, Rng& slips) {
      int a = policies[k].joint_action[static_cast<std::size_t>(env.JointIndexOf(s.cell))];
      PerAgent carried{};
      for (int i = 2; i >= 0; --i, a /= 5)
        carried[i] = env.Slip(a % 5, slips);  // 0 most significant
      return carried;
    });
    EXPECT_NEAR(mc.mean, exact, 4 * mc.se)
        << "policy " << k << ": exact " << exact << ", MC " << mc.mean;
    EXPECT_LT(mc.se, 0.03);
  }
  EXPECT_GT(EvaluateJoint(Rendezvous(TeamParams(0.0)), policies[0].joint_action),
            EvaluateJoint(env, policies[0].joint_action) + 0.1);
}

// The whole pipeline for three slipping agents in-process (4 x 4, goal 6, p = 0.1): the
// centralized phase, pac's codebooks from its Q^pi weighed by its occupancy, the decentralized
// phase; the learned J is its policy's exact value, below the planner's with the same codebooks,
// below the proven bound, below J*(p); one seed gives one run.
TEST(SlipTeam, PacOfThreeAgentsTrainsAndIsEvaluatedExactly) {
  ExperimentParams p = SmallSlipTask(0.1);
  p.environment.agents = 3;
  p.episodes = 20000;
  p.centralized = LearnerParams{};  // UCB: 0.40 of J* after 20000 episodes (seed 2)
  p.q_source = QSource::kPolicy;
  p.pac_weights = PacWeights::kOccupancy;
  const Experiment ex(p);
  const CentralizedRun central = ex.RunCentralized(2);
  EXPECT_LE(central.objective, ex.optimum() + 1e-12);
  EXPECT_NEAR(central.objective, EvaluateJoint(ex.env(), central.policy.joint_action), 1e-12);
  const auto cb = ex.Codebooks(Scheme::kPac, 1, &central, nullptr);
  ASSERT_EQ(cb.size(), 3u);
  const DecentralizedRun run = ex.RunDecentralized(DecentralizedPhase(Scheme::kPac, 1), cb, 2);
  const DecentralizedRun again = ex.RunDecentralized(DecentralizedPhase(Scheme::kPac, 1), cb, 2);
  EXPECT_EQ(run.q, again.q) << "one seed, one run";
  EXPECT_NEAR(run.objective,
              EvaluateDecentralized(ex.env(), run.policy.codebook, run.policy.action), 1e-12);
  const double bound = InformationBound(ex.env(), ex.exact(), cb).bound;
  PlannerOptions po;
  po.restarts = 0;
  po.max_evaluations = 5;  // (each a Gauss-Seidel solve over 4096 states, about 0.15 s)
  const PlannerResult plan = PlanDecentralized(ex.env(), cb, {run.policy}, po);
  EXPECT_GE(plan.objective, run.objective - 1e-12);
  EXPECT_LE(plan.objective, bound + 1e-12);
  EXPECT_LE(bound, ex.optimum() + 1e-12);
  ExperimentParams still = p;
  still.environment.slip = 0.0;
  EXPECT_LT(ex.optimum(), Experiment(still).optimum());
}

// launch/configs/slip.pbtxt's learners on a small slipping task (5 x 5, goal 7, p = 0.1): pac's
// learned policy at B = 1 and 2 comes within 0.01 of J*(p) of the best policy a planner finds
// with the same codebooks, and reaches 0.97 of J*(p) (docs/results.md, "Moves that slip").
TEST(SlipPreset, PacLearnsWithinAHundredthOfItsCodebooksPlanner) {
  ExperimentParams p = LoadConfig(std::string(SAIC_CONFIG_DIR) + "/slip.pbtxt");
  ASSERT_DOUBLE_EQ(p.environment.slip, 0.1);
  p.environment.grid = 5;
  p.environment.goal = 7;
  p.episodes = 50000;
  const Experiment ex(p);
  const CentralizedRun central = ex.RunCentralized(1);
  for (int bits : {1, 2}) {
    const auto cb = ex.Codebooks(Scheme::kPac, bits, &central, nullptr);
    const DecentralizedRun run = ex.RunDecentralized(DecentralizedPhase(Scheme::kPac, bits), cb, 1);
    PlannerOptions po;
    po.restarts = 0;
    const PlannerResult plan = PlanDecentralized(ex.env(), cb, {run.policy}, po);
    EXPECT_GE(run.objective, plan.objective - 0.01 * ex.optimum())
        << "B = " << bits << ": learned " << run.objective / ex.optimum() << ", planner "
        << plan.objective / ex.optimum();
    EXPECT_GE(run.objective, 0.97 * ex.optimum()) << "B = " << bits;
  }
}

}  // namespace
}  // namespace saic
