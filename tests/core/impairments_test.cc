// Tests of exact evaluation over an impaired channel (evaluation.h: ReceptionProbabilities,
// EvaluateImpaired) and of phase 2 trained over one (Experiment::RunDecentralized with a
// channel). Oracles: the channel model's own frequencies, a hand-solved 2x2 case, the exact
// evaluator on a clean channel (learned policies), deterministic limits (e = 1, f = 1), an
// independent Bellman iteration over code pairs, and Monte Carlo episodes through ChannelModel.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "saic/channel_model.h"
#include "saic/check.h"
#include "saic/codebook.h"
#include "saic/environment.h"
#include "saic/evaluation.h"
#include "saic/experiment.h"
#include "saic/plan.h"
#include "saic/rng.h"

namespace saic {
namespace {

ChannelParams Channel(int budget, double erasure, double flip) {
  ChannelParams c;
  c.budget = budget;
  c.erasure = erasure;
  c.flip = flip;
  return c;
}

// A 5x5 task with the best preset's learners (alpha = 1 centralized; hysteretic
// epsilon-greedy decentralized), short enough for the default suite.
ExperimentParams SmallTask(int bits) {
  ExperimentParams p;
  p.environment.grid = 5;
  p.environment.goal = 13;
  p.episodes = 20000;
  p.lanes = 4;
  p.centralized.alpha = 1.0;
  for (LearnerParams* l : {&p.decentralized, &p.full_information}) {
    l->alpha = 0.2;
    l->update = UpdateRule::kHysteretic;
    l->hysteretic_beta = 0.005;
    l->exploration = Exploration::kEpsilonGreedy;
  }
  p.bits = p.budget = bits;
  return p;
}

// A decentralized policy with random codebooks and random action tables sized for `budget`.
DecentralizedPolicy RandomPolicy(const Rendezvous& env, int bits, int budget, Rng& rng) {
  const int n = env.num_cells();
  DecentralizedPolicy dp;
  for (auto& cb : dp.codebook) {
    cb.bits = bits;
    cb.code.resize(static_cast<std::size_t>(n));
    for (int& c : cb.code) c = static_cast<int>(rng.Below(1u << bits));
  }
  const int received = 1 << std::min(bits, budget);
  for (auto& table : dp.action) {
    table.resize(static_cast<std::size_t>(n) * received);
    for (int& a : table) a = static_cast<int>(rng.Below(kNumActions));
  }
  return dp;
}

// The joint policy when agent i always reads code_read(i, partner cell).
template <class F>
JointPolicy JointWithReading(const Rendezvous& env, const DecentralizedPolicy& dp, int received,
                             F code_read) {
  const int n = env.num_cells();
  JointPolicy jp;
  jp.joint_action.resize(static_cast<std::size_t>(n) * n);
  for (int c0 = 0; c0 < n; ++c0)
    for (int c1 = 0; c1 < n; ++c1) {
      const int a0 = dp.action[0][static_cast<std::size_t>(c0) * received + code_read(0, c1)];
      const int a1 = dp.action[1][static_cast<std::size_t>(c1) * received + code_read(1, c0)];
      jp.joint_action[env.JointIndex(c0, c1)] = JointAction(a0, a1);
    }
  return jp;
}

// V by iterating the Bellman equation with the double sum over received code pairs, written
// out independently of EvaluateImpaired's per-agent factorization.
// law[k]: P(c' | c) of the codes agent k sends.
std::vector<double> BellmanOverCodePairs(const Rendezvous& env, const DecentralizedPolicy& dp,
                                         const std::array<std::vector<double>, 2>& law, int budget,
                                         int iterations) {
  const int n = env.num_cells(), goal = env.goal();
  const std::array<int, 2> bits = {dp.codebook[0].bits, dp.codebook[1].bits};
  // m[i]: codes agent i receives (from agent 1 - i).
  const std::array<int, 2> m = {1 << std::min(bits[1], budget), 1 << std::min(bits[0], budget)};
  std::vector<double> v(static_cast<std::size_t>(n) * n, 0.0), next_v = v;
  for (int it = 0; it < iterations; ++it) {
    for (int o0 = 0; o0 < n; ++o0)
      for (int o1 = 0; o1 < n; ++o1) {
        if (o0 == goal || o1 == goal) continue;
        const int sent1 = dp.codebook[1].Encode(o1), sent0 = dp.codebook[0].Encode(o0);
        double value = 0.0;
        for (int r0 = 0; r0 < m[0]; ++r0)      // what agent 0 reads of agent 1's code
          for (int r1 = 0; r1 < m[1]; ++r1) {  // what agent 1 reads of agent 0's code
            const double p = law[1][static_cast<std::size_t>(sent1) * m[0] + r0] *
                             law[0][static_cast<std::size_t>(sent0) * m[1] + r1];
            if (p == 0.0) continue;
            const int n0 = env.NextCell(o0, dp.action[0][static_cast<std::size_t>(o0) * m[0] + r0]);
            const int n1 = env.NextCell(o1, dp.action[1][static_cast<std::size_t>(o1) * m[1] + r1]);
            const int arrived = (n0 == goal) + (n1 == goal);
            if (arrived == 2)
              value += p * env.params().reward_both;
            else if (arrived == 1)
              value += p * env.params().reward_one;
            else
              value += p * env.gamma() * v[env.JointIndex(n0, n1)];
          }
        next_v[env.JointIndex(o0, o1)] = value;
      }
    v.swap(next_v);
  }
  return v;
}

// Monte Carlo episodes through the core's channel model (a stream per direction), no step cap
// (episodes end at the goal or after `max_steps`, whose tail is below gamma^max_steps R2).
struct Estimate {
  double mean = 0.0, se = 0.0;
};
Estimate MonteCarlo(const Rendezvous& env, const DecentralizedPolicy& dp, const ChannelParams& ch,
                    int episodes, std::uint64_t seed, int max_steps = 300) {
  ChannelModel model(ch);
  Rng start = Rng::Stream(seed, HashName("mc"), 0, 0);
  std::array<Rng, 2> wire = {Rng::Stream(seed, HashName("mc"), 1, 0),
                             Rng::Stream(seed, HashName("mc"), 2, 0)};
  const std::array<int, 2> m = {1 << std::min(dp.codebook[1].bits, ch.budget),
                                1 << std::min(dp.codebook[0].bits, ch.budget)};
  double sum = 0.0, sum2 = 0.0;
  for (int e = 0; e < episodes; ++e) {
    JointState s = env.Reset(start);
    double ret = 0.0, discount = 1.0;
    for (int t = 0; t < max_steps; ++t) {
      PerAgent actions{};
      for (int i = 0; i < kNumAgents; ++i) {
        const int j = 1 - i;
        const Delivery d =
            model.Carry(dp.codebook[j].Encode(s.cell[j]), dp.codebook[j].bits, wire[j]);
        actions[i] = dp.action[i][static_cast<std::size_t>(s.cell[i]) * m[i] + d.code];
      }
      const StepResult r = env.Step(s, actions);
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

TEST(ReceptionTest, LawIsADistributionWithTheClosedFormEntries) {
  const double e = 0.2, f = 0.1;
  for (const auto& [bits, budget] : {std::pair{0, 2}, std::pair{1, 2}, std::pair{2, 2},
                                     std::pair{3, 2}, std::pair{4, 1}, std::pair{3, 0}}) {
    const auto law = ReceptionProbabilities(bits, Channel(budget, e, f));
    const int w = std::min(bits, budget);
    ASSERT_EQ(law.size(), static_cast<std::size_t>(1 << bits) << w);
    for (int c = 0; c < (1 << bits); ++c) {
      double sum = 0.0;
      for (int r = 0; r < (1 << w); ++r) {
        const double p = law[(static_cast<std::size_t>(c) << w) + static_cast<std::size_t>(r)];
        EXPECT_GE(p, 0.0);
        sum += p;
        // Closed form: erasure reads 0; otherwise truncation, then independent flips.
        const int h = std::popcount(static_cast<unsigned>(r ^ (c >> (bits - w))));
        const double expect =
            (r == 0 ? e : 0.0) + (1 - e) * std::pow(f, h) * std::pow(1 - f, w - h);
        EXPECT_NEAR(p, expect, 1e-15) << bits << "/" << budget << " " << c << "->" << r;
      }
      EXPECT_NEAR(sum, 1.0, 1e-15) << bits << "/" << budget << " code " << c;
    }
  }
  // Worked entries: 3-bit code 0b101 over C = 2 carries 0b10.
  const auto law = ReceptionProbabilities(3, Channel(2, e, f));
  EXPECT_NEAR(law[5 * 4 + 2], 0.8 * 0.9 * 0.9, 1e-15);        // delivered as is
  EXPECT_NEAR(law[5 * 4 + 0], 0.2 + 0.8 * 0.1 * 0.9, 1e-15);  // erased, or the top bit flipped
  EXPECT_NEAR(law[5 * 4 + 1], 0.8 * 0.1 * 0.1, 1e-15);        // both bits flipped
  // A perfect channel is the identity (with truncation).
  const auto ideal = ReceptionProbabilities(2, Channel(2, 0, 0));
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_EQ(ideal[c * 4 + r], c == r ? 1.0 : 0.0);
}

TEST(ReceptionTest, LawMatchesTheChannelModel) {
  for (const auto& [bits, budget] : {std::pair{2, 2}, std::pair{3, 2}}) {
    const ChannelParams ch = Channel(budget, 0.15, 0.07);
    const auto law = ReceptionProbabilities(bits, ch);
    const int w = std::min(bits, budget);
    ChannelModel model(ch);
    Rng rng(77);
    const int trials = 40000;
    for (int c = 0; c < (1 << bits); ++c) {
      std::vector<int> count(static_cast<std::size_t>(1) << w, 0);
      for (int t = 0; t < trials; ++t)
        ++count[static_cast<std::size_t>(model.Carry(c, bits, rng).code)];
      for (int r = 0; r < (1 << w); ++r) {
        const double p = law[(static_cast<std::size_t>(c) << w) + static_cast<std::size_t>(r)];
        const double freq = count[static_cast<std::size_t>(r)] / static_cast<double>(trials);
        EXPECT_NEAR(freq, p, 5 * std::sqrt(p * (1 - p) / trials) + 1e-12)
            << bits << "/" << budget << " " << c << "->" << r;
      }
    }
  }
}

TEST(ImpairedEvaluationTest, HandCheckedTwoByTwo) {
  // 2x2, goal cell 1 = (1,1). Cells (0-based): 1 and 2 are next to the goal ("A"), 3 is the far
  // corner ("F"). Both codebooks: 1 for A, 0 for F. Policy of either agent: on A, step in when
  // the partner's code reads 1, else stay; on F, move to cell 2 whatever it reads.
  // With p = (1-e)(1-f) (a 1 read as 1) and q = (1-e) f (a 0 read as 1):
  //   V_AA = (R2 p^2 + R1 2p(1-p)) / (1 - gamma (1-p)^2)   (nobody moves: the same state)
  //   V_AF = q R1 + (1 - q) gamma V_AA                       (the far agent reaches A)
  //   V_FF = gamma V_AA
  //   J = (4 V_AA + 4 V_AF + V_FF) / 9; at e = f = 0 it is J* = 85/9; at e = 1 it is 0.
  EnvironmentParams p;
  p.grid = 2;
  p.goal = 1;
  const Rendezvous env(p);
  DecentralizedPolicy dp;
  Codebook cb;
  cb.bits = 1;
  cb.code = {0, 1, 1, 0};
  dp.codebook = {cb, cb};
  const std::vector<int> table = {kStay, kStay,   // goal (never used)
                                  kStay, kLeft,   // cell 1: code 0 stay, code 1 step in
                                  kStay, kDown,   // cell 2
                                  kLeft, kLeft};  // cell 3 -> cell 2
  dp.action = {table, table};
  const double gamma = 0.9;
  for (const auto& [e, f] : {std::pair{0.0, 0.0}, std::pair{1.0, 0.0}, std::pair{0.5, 0.0},
                             std::pair{0.0, 0.1}, std::pair{0.3, 0.2}, std::pair{0.0, 1.0}}) {
    const double pp = (1 - e) * (1 - f), q = (1 - e) * f;
    const double v_aa = (10 * pp * pp + 2 * pp * (1 - pp)) / (1 - gamma * (1 - pp) * (1 - pp));
    const double v_af = q + (1 - q) * gamma * v_aa;
    const double j = (4 * v_aa + 4 * v_af + gamma * v_aa) / 9;
    std::vector<double> v;
    EXPECT_NEAR(EvaluateImpaired(env, dp, Channel(1, e, f), &v), j, 1e-13) << e << "," << f;
    EXPECT_NEAR(v[env.JointIndex(1, 2)], v_aa, 1e-13);
    EXPECT_NEAR(v[env.JointIndex(2, 3)], v_af, 1e-13);
    EXPECT_NEAR(v[env.JointIndex(3, 3)], gamma * v_aa, 1e-13);
    EXPECT_EQ(v[env.JointIndex(0, 3)], 0.0);  // a terminal state
  }
  EXPECT_NEAR(EvaluateImpaired(env, dp, Channel(1, 0, 0)), 85.0 / 9, 1e-13);
  EXPECT_NEAR(EvaluateImpaired(env, dp, Channel(1, 0, 0)), env.ClosedFormOptimum(), 1e-13);
  EXPECT_EQ(EvaluateImpaired(env, dp, Channel(1, 1, 0)), 0.0);
  // Always erased, the agents act on the code-0 column: "always towards the goal" gives each
  // agent its own arrival time d in {1, 1, 2}; equal times pay R2 gamma^(d-1), else R1.
  dp.action[0] = dp.action[1] = {kStay, kStay, kLeft, kLeft, kDown, kDown, kLeft, kLeft};
  EXPECT_NEAR(EvaluateImpaired(env, dp, Channel(1, 1, 0)), (4 * 10 + 9 + 4 * 1) / 9.0, 1e-13);
}

TEST(ImpairedEvaluationTest, CleanChannelEqualsTheExactEvaluatorOnLearnedPolicies) {
  for (int bits : {1, 2}) {
    const Experiment ex(SmallTask(bits));
    const CentralizedRun central = ex.RunCentralized(1);
    const DecentralizedRun full = ex.RunFullInformation(1);
    std::vector<DecentralizedRun> runs;
    for (Scheme s : {Scheme::kSaic, Scheme::kCic, Scheme::kPac, Scheme::kNoComm}) {
      const auto cb = s == Scheme::kNoComm
                          ? std::vector<Codebook>{NoCommunicationCodebook(ex.env()),
                                                  NoCommunicationCodebook(ex.env())}
                          : ex.Codebooks(s, bits, &central, &full);
      runs.push_back(ex.RunDecentralized(DecentralizedPhase(s, bits), cb, 1));
    }
    runs.push_back(full);
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const DecentralizedRun& run = runs[k];
      const int budget = k + 1 == runs.size() ? 30 : bits;
      const JointPolicy jp = ToJointPolicy(ex.env(), run.policy);
      std::vector<double> v_impaired, v_linear;
      const double j = EvaluateImpaired(ex.env(), run.policy, Channel(budget, 0, 0), &v_impaired);
      EvaluateLinear(ex.env(), jp, &v_linear);
      EXPECT_NEAR(j, Evaluate(ex.env(), jp), 1e-12) << "B " << bits << " run " << k;
      EXPECT_NEAR(j, run.objective, 1e-12) << "B " << bits << " run " << k;
      ASSERT_EQ(v_impaired.size(), v_linear.size());
      for (std::size_t s = 0; s < v_linear.size(); ++s)
        ASSERT_NEAR(v_impaired[s], v_linear[s], 1e-12)
            << "B " << bits << " run " << k << " state " << s;
    }
    // The learned policies are not trivial: pac is near the optimum.
    EXPECT_GT(runs[2].objective / ex.optimum(), 0.9) << "B " << bits;
  }
}

TEST(ImpairedEvaluationTest, CertainErasureOrCertainFlipIsADeterministicPolicy) {
  Rng rng(2024);
  for (const auto& [grid, goal] : {std::pair{3, 5}, std::pair{4, 6}, std::pair{8, 22}}) {
    EnvironmentParams p;
    p.grid = grid;
    p.goal = goal;
    const Rendezvous env(p);
    for (const auto& [bits, budget] : {std::pair{1, 1}, std::pair{2, 2}, std::pair{3, 2}}) {
      const DecentralizedPolicy dp = RandomPolicy(env, bits, budget, rng);
      const int w = std::min(bits, budget), received = 1 << w;
      // e = 1: every code reads 0.
      const JointPolicy erased = JointWithReading(env, dp, received, [](int, int) { return 0; });
      EXPECT_NEAR(EvaluateImpaired(env, dp, Channel(budget, 1, 0)), EvaluateLinear(env, erased),
                  1e-12)
          << grid << " " << bits << "/" << budget;
      // e = 0, f = 1: every carried bit is inverted.
      const JointPolicy inverted = JointWithReading(env, dp, received, [&](int i, int cell) {
        return (dp.codebook[1 - i].Encode(cell) >> (bits - w)) ^ (received - 1);
      });
      EXPECT_NEAR(EvaluateImpaired(env, dp, Channel(budget, 0, 1)), EvaluateLinear(env, inverted),
                  1e-12)
          << grid << " " << bits << "/" << budget;
      // e = f = 0 with truncation (B > C): the C most significant bits.
      const JointPolicy truncated = JointWithReading(env, dp, received, [&](int i, int cell) {
        return dp.codebook[1 - i].Encode(cell) >> (bits - w);
      });
      EXPECT_NEAR(EvaluateImpaired(env, dp, Channel(budget, 0, 0)), Evaluate(env, truncated), 1e-12)
          << grid << " " << bits << "/" << budget;
    }
  }
}

TEST(ImpairedEvaluationTest, AgreesWithBellmanIterationOverCodePairs) {
  Rng rng(31);
  EnvironmentParams p;
  p.grid = 4;
  p.goal = 7;
  p.gamma = 0.8;
  p.reward_one = 2.0;
  const Rendezvous env(p);
  for (const auto& [bits, budget] : {std::pair{1, 1}, std::pair{2, 2}, std::pair{3, 2}}) {
    for (const auto& [e, f] : {std::pair{0.1, 0.0}, std::pair{0.0, 0.2}, std::pair{0.4, 0.3}}) {
      const DecentralizedPolicy dp = RandomPolicy(env, bits, budget, rng);
      const ChannelParams ch = Channel(budget, e, f);
      std::vector<double> v;
      const double j = EvaluateImpaired(env, dp, ch, &v);
      const std::vector<double> bellman = BellmanOverCodePairs(
          env, dp, {ReceptionProbabilities(bits, ch), ReceptionProbabilities(bits, ch)}, budget,
          400);
      EXPECT_NEAR(j, AverageOverStart(env, bellman), 1e-10);
      for (std::size_t s = 0; s < v.size(); ++s)
        ASSERT_NEAR(v[s], bellman[s], 1e-10)
            << bits << "/" << budget << " " << e << "," << f << " " << s;
      // The per-bit law with equal probabilities is the uniform one.
      EXPECT_NEAR(EvaluateImpairedPerBit(env, dp, budget, e, std::vector<double>(3, f)), j, 1e-13);
      // One bit flipped at a time (the most and the least significant carried bit).
      const int w = std::min(bits, budget);
      for (int bit : {0, w - 1}) {
        std::vector<double> per_bit(static_cast<std::size_t>(w), 0.0);
        per_bit[static_cast<std::size_t>(bit)] = std::max(f, 0.25);
        const auto law = ReceptionProbabilities(bits, budget, e, per_bit);
        const std::vector<double> b = BellmanOverCodePairs(env, dp, {law, law}, budget, 400);
        std::vector<double> vb;
        EXPECT_NEAR(EvaluateImpairedPerBit(env, dp, budget, e, per_bit, &vb),
                    AverageOverStart(env, b), 1e-10);
        for (std::size_t s = 0; s < vb.size(); ++s)
          ASSERT_NEAR(vb[s], b[s], 1e-10) << "bit " << bit << " " << s;
      }
    }
  }
}

TEST(ReceptionTest, PerBitLawHasTheClosedFormEntries) {
  // 2 bits, only the most significant one flips (0.3), erasure 0.1.
  const auto law = ReceptionProbabilities(2, 2, 0.1, {0.0, 0.3});
  ASSERT_EQ(law.size(), 16u);
  EXPECT_NEAR(law[3 * 4 + 3], 0.9 * 0.7, 1e-15);
  EXPECT_NEAR(law[3 * 4 + 1], 0.9 * 0.3, 1e-15);
  EXPECT_EQ(law[3 * 4 + 2], 0.0);  // the low bit never flips
  EXPECT_NEAR(law[3 * 4 + 0], 0.1, 1e-15);
  EXPECT_NEAR(law[2 * 4 + 0], 0.1 + 0.9 * 0.3, 1e-15);
  // Equal probabilities give the uniform law; bits beyond the list never flip.
  EXPECT_EQ(ReceptionProbabilities(3, 2, 0.2, {0.1, 0.1}),
            ReceptionProbabilities(3, Channel(2, 0.2, 0.1)));
  EXPECT_EQ(ReceptionProbabilities(2, 2, 0.0, {0.1}),
            ReceptionProbabilities(2, 2, 0.0, {0.1, 0.0}));
  EXPECT_THROW(ReceptionProbabilities(2, 2, 0.0, {1.5}), InputError);
}

TEST(ImpairedEvaluationTest, MatchesMonteCarloWithTheChannelModel) {
  // Learned policies (5x5, B = 2 and a 3-bit code over C = 2), episodes through ChannelModel.
  ExperimentParams params = SmallTask(2);
  params.environment.step_cap = 0;
  const Experiment ex(params);
  const CentralizedRun central = ex.RunCentralized(3);
  const DecentralizedRun full = ex.RunFullInformation(3);
  const DecentralizedRun pac = ex.RunDecentralized(
      DecentralizedPhase(Scheme::kPac, 2), ex.Codebooks(Scheme::kPac, 2, &central, nullptr), 3);
  const DecentralizedRun cic = ex.RunDecentralized(
      DecentralizedPhase(Scheme::kCic, 2), ex.Codebooks(Scheme::kCic, 2, nullptr, &full), 3);
  const DecentralizedRun cic3 =
      ex.RunDecentralized(DecentralizedPhase(Scheme::kCic, 3),
                          ex.Codebooks(Scheme::kCic, 3, nullptr, &full), 3, Channel(2, 0.1, 0.05));
  struct Case {
    const DecentralizedRun* run;
    ChannelParams channel;
  };
  const std::vector<Case> cases = {{&pac, Channel(2, 0.2, 0.0)},
                                   {&pac, Channel(2, 0.0, 0.1)},
                                   {&cic, Channel(2, 0.3, 0.05)},
                                   {&cic3, Channel(2, 0.1, 0.05)}};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const double exact = EvaluateImpaired(ex.env(), cases[k].run->policy, cases[k].channel);
    const Estimate mc = MonteCarlo(ex.env(), cases[k].run->policy, cases[k].channel, 60000, 10 + k);
    EXPECT_NEAR(mc.mean, exact, 4 * mc.se)
        << "case " << k << ": exact " << exact << ", MC " << mc.mean << " +- " << mc.se;
    EXPECT_LT(mc.se, 0.03);
  }
  // The impairments matter (so the agreement above is not vacuous).
  EXPECT_LT(EvaluateImpaired(ex.env(), pac.policy, Channel(2, 0.2, 0.0)), pac.objective - 0.1);
  EXPECT_NEAR(cic3.objective, EvaluateImpaired(ex.env(), cic3.policy, Channel(2, 0.1, 0.05)),
              1e-15);
}

TEST(ImpairedTrainingTest, PhaseTwoLearnsOverTheGivenChannel) {
  const Experiment ex(SmallTask(2));
  const CentralizedRun central = ex.RunCentralized(2);
  const auto cb = ex.Codebooks(Scheme::kSaic, 2, &central, nullptr);
  const PlannedPhase phase = DecentralizedPhase(Scheme::kSaic, 2);
  const DecentralizedRun clean = ex.RunDecentralized(phase, cb, 2);
  // An explicit perfect channel is the default phase.
  const DecentralizedRun same = ex.RunDecentralized(phase, cb, 2, phase.channel);
  EXPECT_EQ(same.q, clean.q);
  EXPECT_EQ(same.objective, clean.objective);
  EXPECT_EQ(phase.channel.budget, 2);
  EXPECT_EQ(FullInformationPhase().channel.budget, kPerfectChannelBudget);
  // Over an impaired channel: other tables, reproducible, evaluated over that channel.
  const ChannelParams noisy = Channel(2, 0.2, 0.05);
  const DecentralizedRun a = ex.RunDecentralized(phase, cb, 2, noisy);
  const DecentralizedRun b = ex.RunDecentralized(phase, cb, 2, noisy);
  EXPECT_NE(a.q, clean.q);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.objective, b.objective);
  EXPECT_EQ(a.objective, EvaluateImpaired(ex.env(), a.policy, noisy));
  EXPECT_GT(a.objective, 0.0);
}

}  // namespace
}  // namespace saic
