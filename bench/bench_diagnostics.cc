// Diagnostic variants (BM_Diag_*): where the decentralized path loses time against
// BM_BareLoop. Each variant changes one thing relative to its neighbour, all in this file (the
// core is not touched), on the same task and algorithm as BM_Decentralized/<rule>. A variant
// whose steps/episode equals its core counterpart's makes the very same run (same choices,
// same Q tables); the others differ only in how they consume the random streams.
//
//   BM_Diag_BareLoopTabularQ/<rule>  BM_BareLoop's loop, but the agents are saic::TabularQ
//                                    (Act / Update): the cost of the learner alone.
//   BM_Diag_BareLoopFastQ/<variant>  the same loop with FastQ agents (below), switching on one
//                                    change at a time: ucb (as TabularQ) -> ucb_untried_flag ->
//                                    ucb_block (UCB scale precomputed in blocks) ->
//                                    ucb_block_exactargmax (branch-free argmax);
//                                    ucb_block_onedraw and ucb_every64 are inexact comparisons;
//                                    egreedy / hysteretic with and without the branch-free argmax.
//   BM_Diag_LocalTeam/<rule>         RunPhase with a copy of DecentralizedTeam that reads the
//                                    partner's code straight from the codebook instead of
//                                    calling ChannelModel::Carry (out of line, checks, stats).
//   BM_Diag_LocalTeamFastQ/<rule>    as above, with FastQLearner (every exact change at once):
//                                    what the decentralized path could do.
//   BM_Diag_LocalTeamFastQLean/<rule> as above without returns and visit counts in the record.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "saic/codebook.h"
#include "saic/environment.h"
#include "saic/learner.h"
#include "saic/rng.h"
#include "saic/runner.h"

namespace {

using saic::Codebook;
using saic::JointState;
using saic::kNumAgents;
using saic::kNumActions;
using saic::LearnerParams;
using saic::PhaseOptions;
using saic::PhaseRecord;
using saic::Rendezvous;
using saic::Rng;
using saic::Slot;

constexpr std::int64_t kEpisodes = 20000;
constexpr std::uint64_t kSeed = 1;

const Rendezvous& Env() {
  static const Rendezvous env{saic::EnvironmentParams{}};
  return env;
}

Codebook TwoBitCodebook(const Rendezvous& env) {
  Codebook cb;
  cb.bits = 2;
  cb.code.resize(static_cast<std::size_t>(env.num_cells()));
  for (int c = 0; c < env.num_cells(); ++c) cb.code[c] = c * 4 / env.num_cells();
  return cb;
}

void Report(benchmark::State& state, std::int64_t steps, std::int64_t episodes) {
  state.SetItemsProcessed(steps);
  state.counters["episodes/s"] =
      benchmark::Counter(static_cast<double>(episodes), benchmark::Counter::kIsRate);
  state.counters["steps/episode"] =
      episodes > 0 ? static_cast<double>(steps) / static_cast<double>(episodes) : 0.0;
}

enum class Rule { kUcb, kEpsilonGreedy, kHysteretic };

LearnerParams RuleParams(Rule rule) {
  LearnerParams p;
  p.gamma = Env().gamma();
  if (rule != Rule::kUcb) p.exploration = saic::Exploration::kEpsilonGreedy;
  if (rule == Rule::kHysteretic) {
    p.update = saic::UpdateRule::kHysteretic;
    p.alpha = 0.2;
    p.hysteretic_beta = 0.005;
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// A learner with the suggested changes, the same results as saic::TabularQ for what it has:
// Q-learning and hysteretic updates, epsilon-greedy and UCB exploration, and only TabularQ's
// defaults otherwise (random ties, count_init 0, ln t, c > 0, no greedy tail).

class FastQ {
 public:
  // How UCB's c*sqrt(ln t) is computed: kPerStep as TabularQ (a log and a sqrt on the critical
  // path of every Act); kBlock precomputes it for the next kScaleBlock values of t in one loop
  // (the same values bit for bit, but computed off the critical path); kEvery64 recomputes it
  // every 64 steps only (an approximation, only to measure what the log and sqrt cost).
  // untried_flag marks an untried action by 1/sqrt(N) = +inf instead of reading N in Act
  // (exact: the same choices as TabularQ). With untried_flag, the UCB argmax is one of
  //   kReservoir: TabularQ's compare-and-branch per action with a running reservoir for ties;
  //   kOneDraw:   branch-free max and compare masks, ties broken by one draw among the
  //               maximisers (uniform too, but it consumes the stream differently from the
  //               reservoir, so runs are not bit-identical to TabularQ's);
  //   kExact:     branch-free argmax when no action ties the running maximum (then the
  //               reservoir draws nothing), else the reservoir loop: bit-identical to TabularQ.
  enum class UcbScale { kPerStep, kBlock, kEvery64 };
  enum class Argmax { kReservoir, kOneDraw, kExact };
  static constexpr int kScaleBlock = 256;

  FastQ(int num_states, const LearnerParams& params, std::int64_t phase_episodes,
        UcbScale ucb_scale = UcbScale::kPerStep, bool untried_flag = false,
        Argmax argmax = Argmax::kReservoir)
      : p_(params),
        ucb_scale_(ucb_scale),
        untried_flag_(untried_flag),
        argmax_(argmax),
        ucb_(params.exploration == saic::Exploration::kUcb),
        horizon_(params.epsilon_decay_fraction * static_cast<double>(phase_episodes)),
        down_rate_(params.update == saic::UpdateRule::kHysteretic ? params.hysteretic_beta
                                                                   : params.alpha),
        q_(static_cast<std::size_t>(num_states) * kNumActions, params.q_init),
        n_(q_.size(), 0.0),
        inv_sqrt_n_(ucb_ ? q_.size() : 0,
                    untried_flag ? std::numeric_limits<double>::infinity() : 0.0) {}

  const std::vector<double>& q_values() const { return q_; }

  int Act(int x, std::int64_t episode, Rng& rng) {
    ++t_;
    const double* row = &q_[static_cast<std::size_t>(x) * kNumActions];
    if (!ucb_) {
      if (episode != eps_episode_) {  // once per episode, not once per step
        eps_episode_ = episode;
        const double f = horizon_ > 0.0 ? std::min(1.0, static_cast<double>(episode) / horizon_)
                                        : 1.0;
        eps_ = p_.epsilon_start + (p_.epsilon_end - p_.epsilon_start) * f;
      }
      if (rng.Uniform() < eps_) return static_cast<int>(rng.Below(kNumActions));
      if (argmax_ == Argmax::kExact) {
        const int a = FastArgmax(row);
        if (a >= 0) return a;
      }
      return Greedy(row, rng);
    }
    switch (ucb_scale_) {
      case UcbScale::kPerStep:
        scale_ = p_.ucb_c * std::sqrt(std::log(static_cast<double>(t_)));
        break;
      case UcbScale::kBlock:
        if (t_ >= block_end_) {
          block_start_ = t_;
          block_end_ = t_ + kScaleBlock;
          for (int k = 0; k < kScaleBlock; ++k)
            block_[k] = p_.ucb_c * std::sqrt(std::log(static_cast<double>(t_ + k)));
        }
        scale_ = block_[t_ - block_start_];
        break;
      case UcbScale::kEvery64:
        if (t_ % 64 == 1) scale_ = p_.ucb_c * std::sqrt(std::log(static_cast<double>(t_)));
        break;
    }
    const double* inv = &inv_sqrt_n_[static_cast<std::size_t>(x) * kNumActions];
    int best = 0;
    double best_v = -std::numeric_limits<double>::infinity();
    std::uint32_t ties = 0;
    if (untried_flag_) {
      // inf * scale is inf for scale > 0; at t = 1 (scale 0) every action is untried.
      const double scale = scale_ > 0.0 ? scale_ : std::numeric_limits<double>::min();
      if (argmax_ == Argmax::kExact) {
        std::array<double, kNumActions> v;
        for (int a = 0; a < kNumActions; ++a) v[a] = row[a] + scale * inv[a];
        const int arg = FastArgmax(v.data());
        if (arg >= 0) return arg;
        // else: the reservoir loop below, drawing as TabularQ does
      } else if (argmax_ == Argmax::kOneDraw) {
        std::array<double, kNumActions> v;
        double m = -std::numeric_limits<double>::infinity();
        for (int a = 0; a < kNumActions; ++a) {
          v[a] = row[a] + scale * inv[a];
          m = v[a] > m ? v[a] : m;
        }
        unsigned mask = 0;
        for (int a = 0; a < kNumActions; ++a) mask |= static_cast<unsigned>(v[a] == m) << a;
        if ((mask & (mask - 1)) == 0) return std::countr_zero(mask);
        auto r = static_cast<int>(rng.Below(static_cast<std::uint32_t>(std::popcount(mask))));
        for (int a = 0; a < kNumActions; ++a)
          if ((mask >> a & 1u) != 0 && r-- == 0) return a;
        return 0;  // unreachable
      }
      for (int a = 0; a < kNumActions; ++a) {
        const double v = row[a] + scale * inv[a];
        if (v > best_v) {
          best_v = v;
          best = a;
          ties = 1;
        } else if (v == best_v) {
          ++ties;
          if (rng.Below(ties) == 0) best = a;
        }
      }
      return best;
    }
    const double* n = &n_[static_cast<std::size_t>(x) * kNumActions];
    for (int a = 0; a < kNumActions; ++a) {
      const double v =
          n[a] == 0.0 ? std::numeric_limits<double>::infinity() : row[a] + scale_ * inv[a];
      if (v > best_v) {
        best_v = v;
        best = a;
        ties = 1;
      } else if (v == best_v) {
        ++ties;
        if (rng.Below(ties) == 0) best = a;
      }
    }
    return best;
  }

  void Update(int x, int a, double r, int x_next, bool terminal, Rng&) {
    const std::size_t i = static_cast<std::size_t>(x) * kNumActions + a;
    n_[i] += 1.0;
    if (ucb_) inv_sqrt_n_[i] = 1.0 / std::sqrt(n_[i]);
    double target = r;
    if (!terminal) {
      const double* row = &q_[static_cast<std::size_t>(x_next) * kNumActions];
      double m = row[0];
      for (int b = 1; b < kNumActions; ++b) m = row[b] > m ? row[b] : m;
      target += p_.gamma * m;
    }
    const double delta = target - q_[i];
    // Both rates in registers before the select, so that it compiles to a blend, not a branch
    // on the sign of delta (which is unpredictable under hysteretic updates).
    const double up = p_.alpha, down = down_rate_;
    q_[i] += (delta < 0.0 ? down : up) * delta;
  }

 private:
  // The argmax of v[0..4] when TabularQ's running reservoir would draw nothing (no v[a] equals
  // the maximum of v[0..a-1]), else -1. Branch-free: maxsd, compares and a count of zeros.
  static int FastArgmax(const double* v) {
    double m = v[0];
    unsigned tie = 0;
    for (int a = 1; a < kNumActions; ++a) {
      tie |= static_cast<unsigned>(v[a] == m);
      m = v[a] > m ? v[a] : m;  // maxsd
    }
    unsigned at = 0;
    for (int a = 0; a < kNumActions; ++a) at |= static_cast<unsigned>(v[a] == m) << a;
    return tie == 0 ? std::countr_zero(at) : -1;
  }

  static int Greedy(const double* row, Rng& rng) {
    int best = 0;
    double best_v = row[0];
    std::uint32_t ties = 1;
    for (int a = 1; a < kNumActions; ++a) {
      if (row[a] > best_v) {
        best_v = row[a];
        best = a;
        ties = 1;
      } else if (row[a] == best_v) {
        ++ties;
        if (rng.Below(ties) == 0) best = a;
      }
    }
    return best;
  }

  LearnerParams p_;
  UcbScale ucb_scale_;
  bool untried_flag_;
  Argmax argmax_;
  std::array<double, kScaleBlock> block_{};
  std::int64_t block_start_ = 0, block_end_ = 0;
  bool ucb_;
  double scale_ = 0.0;
  double horizon_;
  double down_rate_;  // the rate of negative TD errors
  std::int64_t t_ = 0;
  std::int64_t eps_episode_ = -1;
  double eps_ = 1.0;
  std::vector<double> q_, n_, inv_sqrt_n_;
};

// ---------------------------------------------------------------------------------------------
// DecentralizedTeam's layout and logic (per-lane vectors, same stream roles), minus the
// ChannelModel: the received code is the codebook entry (budget >= B, no impairments).

template <class Learner>
class LocalTeam {
 public:
  LocalTeam(const Rendezvous& env, const Codebook& cb, const LearnerParams& params,
            const PhaseOptions& opt)
      : codebook_(cb) {
    codes_ = cb.num_codes();
    for (int i = 0; i < kNumAgents; ++i)
      learners_.emplace_back(env.num_cells() * codes_, kNumActions, params, opt.episodes);
    const auto lanes = static_cast<std::size_t>(opt.lanes);
    for (std::size_t l = 0; l < lanes; ++l)
      for (int i = 0; i < kNumAgents; ++i)
        rng_[i].push_back(Rng::Stream(opt.seed, opt.purpose, saic::kRoleLearner + i, l));
    for (int i = 0; i < kNumAgents; ++i) {
      x_[i].assign(lanes, 0);
      a_[i].assign(lanes, 0);
      for (auto& v : x_next_[i]) v.assign(lanes, 0);
    }
  }

  int stuck_steps() const { return 0; }
  void Observe(int lane, const JointState& s, Slot slot) {
    for (int i = 0; i < kNumAgents; ++i)
      x_next_[i][slot][lane] = s.cell[i] * codes_ + codebook_.code[s.cell[1 - i]];
  }
  void Learn(int lane, double reward, bool terminal, bool /*stuck*/, Slot slot) {
    for (int i = 0; i < kNumAgents; ++i)
      learners_[i].Update(x_[i][lane], a_[i][lane], reward, x_next_[i][slot][lane], terminal,
                          rng_[i][lane]);
  }
  void Act(int lane, std::int64_t episode, std::array<int, kNumAgents>& actions) {
    for (int i = 0; i < kNumAgents; ++i) {
      x_[i][lane] = x_next_[i][saic::kCurrent][lane];
      a_[i][lane] = learners_[i].Act(x_[i][lane], episode, rng_[i][lane]);
      actions[i] = a_[i][lane];
    }
  }
  const Learner& learner(int i) const { return learners_[i]; }

 private:
  Codebook codebook_;
  int codes_ = 1;
  std::vector<Learner> learners_;
  std::array<std::vector<Rng>, kNumAgents> rng_;
  std::array<std::vector<int>, kNumAgents> x_, a_;
  std::array<std::array<std::vector<int>, 2>, kNumAgents> x_next_;
};

// FastQ with every change that keeps TabularQ's results bit for bit (cached epsilon, 1/sqrt(N)
// only under UCB, branch-free hysteretic rate, UCB scale in blocks, untried flag, branch-free
// argmax with the reservoir as the tie fallback), with TabularQ's constructor signature.
class FastQLearner : public FastQ {
 public:
  FastQLearner(int num_states, int /*num_actions*/, const LearnerParams& params,
               std::int64_t phase_episodes)
      : FastQ(num_states, params, phase_episodes, UcbScale::kBlock, true, Argmax::kExact) {}
};

template <class Team>
void RunLocalTeam(benchmark::State& state, Rule rule, bool lean = false) {
  const Rendezvous& env = Env();
  const LearnerParams params = RuleParams(rule);
  const Codebook cb = TwoBitCodebook(env);
  PhaseOptions opt;
  opt.episodes = kEpisodes;
  opt.seed = kSeed;
  opt.purpose = saic::HashName("bench");
  if (lean) {
    opt.record_returns = false;
    opt.visit_tail_fraction = 0.0;
  }
  std::int64_t steps = 0, episodes = 0;
  for (auto _ : state) {
    Team team(env, cb, params, opt);
    const PhaseRecord rec = saic::RunPhase(env, team, opt);
    benchmark::DoNotOptimize(rec.steps);
    benchmark::DoNotOptimize(team.learner(0).q_values().data());
    benchmark::DoNotOptimize(team.learner(1).q_values().data());
    steps += rec.steps;
    episodes += opt.episodes;
  }
  Report(state, steps, episodes);
}

void BM_Diag_LocalTeam(benchmark::State& state, Rule rule) {
  RunLocalTeam<LocalTeam<saic::TabularQ>>(state, rule);
}
BENCHMARK_CAPTURE(BM_Diag_LocalTeam, ucb, Rule::kUcb)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_LocalTeam, egreedy, Rule::kEpsilonGreedy)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_LocalTeam, hysteretic, Rule::kHysteretic)
    ->Unit(benchmark::kMillisecond);

void BM_Diag_LocalTeamFastQ(benchmark::State& state, Rule rule) {
  RunLocalTeam<LocalTeam<FastQLearner>>(state, rule);
}
BENCHMARK_CAPTURE(BM_Diag_LocalTeamFastQ, ucb, Rule::kUcb)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_LocalTeamFastQ, egreedy, Rule::kEpsilonGreedy)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_LocalTeamFastQ, hysteretic, Rule::kHysteretic)
    ->Unit(benchmark::kMillisecond);

// As LocalTeamFastQ, without the phase record's bookkeeping: record_returns = false and
// visit_tail_fraction = 0 (no per-step visit counts).
void BM_Diag_LocalTeamFastQLean(benchmark::State& state, Rule rule) {
  RunLocalTeam<LocalTeam<FastQLearner>>(state, rule, true);
}
BENCHMARK_CAPTURE(BM_Diag_LocalTeamFastQLean, egreedy, Rule::kEpsilonGreedy)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_LocalTeamFastQLean, hysteretic, Rule::kHysteretic)
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------------------------
// BM_BareLoop's loop with pluggable agents: TabularQ (core) or the UCB bare agent.

constexpr int kCells = 64, kGoal = 21, kCodes = 4, kCap = 100;

std::array<int, kCells * kNumActions> NextTable() {
  std::array<int, kCells * kNumActions> next{};
  for (int c = 0; c < kCells; ++c)
    for (int a = 0; a < kNumActions; ++a) next[c * kNumActions + a] = Env().NextCell(c, a);
  return next;
}

inline int Start(Rng& rng) {
  const int c = static_cast<int>(rng.Below(kCells - 1));
  return c >= kGoal ? c + 1 : c;
}

// Agent: int Act(int x, episode, Rng&); void Update(x, a, r, x_next, terminal, Rng&).
template <class Agent>
std::int64_t BareEpisodes(Agent& agent0, Agent& agent1, Rng& env_rng, Rng& rng0, Rng& rng1,
                          const std::array<int, kCells * kNumActions>& next) {
  std::int64_t steps = 0;
  for (std::int64_t ep = 0; ep < kEpisodes; ++ep) {
    int c0 = Start(env_rng), c1 = Start(env_rng);
    for (int t = 1;; ++t) {
      const int x0 = c0 * kCodes + (c1 >> 4), x1 = c1 * kCodes + (c0 >> 4);
      const int a0 = agent0.Act(x0, ep, rng0), a1 = agent1.Act(x1, ep, rng1);
      const int n0 = next[c0 * kNumActions + a0], n1 = next[c1 * kNumActions + a1];
      ++steps;
      const int arrived = (n0 == kGoal) + (n1 == kGoal);
      const double r = arrived == 2 ? 10.0 : arrived == 1 ? 1.0 : 0.0;
      const int y0 = n0 * kCodes + (n1 >> 4), y1 = n1 * kCodes + (n0 >> 4);
      agent0.Update(x0, a0, r, y0, arrived > 0, rng0);
      agent1.Update(x1, a1, r, y1, arrived > 0, rng1);
      c0 = n0;
      c1 = n1;
      if (arrived > 0 || t == kCap) break;
    }
  }
  return steps;
}

void BM_Diag_BareLoopTabularQ(benchmark::State& state, Rule rule) {
  const LearnerParams params = RuleParams(rule);
  const auto next = NextTable();
  std::int64_t steps = 0, episodes = 0;
  for (auto _ : state) {
    saic::TabularQ q0(kCells * kCodes, kNumActions, params, kEpisodes);
    saic::TabularQ q1(kCells * kCodes, kNumActions, params, kEpisodes);
    Rng env_rng = Rng::Stream(kSeed, 7, 0, 0);
    Rng rng0 = Rng::Stream(kSeed, 7, 1, 0), rng1 = Rng::Stream(kSeed, 7, 2, 0);
    steps += BareEpisodes(q0, q1, env_rng, rng0, rng1, next);
    benchmark::DoNotOptimize(q0.q_values().data());
    benchmark::DoNotOptimize(q1.q_values().data());
    episodes += kEpisodes;
  }
  Report(state, steps, episodes);
}
BENCHMARK_CAPTURE(BM_Diag_BareLoopTabularQ, ucb, Rule::kUcb)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopTabularQ, egreedy, Rule::kEpsilonGreedy)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopTabularQ, hysteretic, Rule::kHysteretic)
    ->Unit(benchmark::kMillisecond);

void BM_Diag_BareLoopFastQ(benchmark::State& state, Rule rule, FastQ::UcbScale ucb_scale,
                           bool untried_flag, FastQ::Argmax argmax = FastQ::Argmax::kReservoir) {
  const LearnerParams params = RuleParams(rule);
  const auto next = NextTable();
  std::int64_t steps = 0, episodes = 0;
  for (auto _ : state) {
    FastQ q0(kCells * kCodes, params, kEpisodes, ucb_scale, untried_flag, argmax);
    FastQ q1(kCells * kCodes, params, kEpisodes, ucb_scale, untried_flag, argmax);
    Rng env_rng = Rng::Stream(kSeed, 7, 0, 0);
    Rng rng0 = Rng::Stream(kSeed, 7, 1, 0), rng1 = Rng::Stream(kSeed, 7, 2, 0);
    steps += BareEpisodes(q0, q1, env_rng, rng0, rng1, next);
    benchmark::DoNotOptimize(q0.q_values().data());
    benchmark::DoNotOptimize(q1.q_values().data());
    episodes += kEpisodes;
  }
  Report(state, steps, episodes);
}
using UcbScale = FastQ::UcbScale;
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, ucb, Rule::kUcb, UcbScale::kPerStep, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, ucb_untried_flag, Rule::kUcb, UcbScale::kPerStep, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, ucb_block, Rule::kUcb, UcbScale::kBlock, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, ucb_block_exactargmax, Rule::kUcb, UcbScale::kBlock,
                  true, FastQ::Argmax::kExact)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, ucb_block_onedraw, Rule::kUcb, UcbScale::kBlock,
                  true, FastQ::Argmax::kOneDraw)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, ucb_every64, Rule::kUcb, UcbScale::kEvery64, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, egreedy, Rule::kEpsilonGreedy, UcbScale::kPerStep,
                  false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, egreedy_exactargmax, Rule::kEpsilonGreedy,
                  UcbScale::kPerStep, false, FastQ::Argmax::kExact)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, hysteretic, Rule::kHysteretic, UcbScale::kPerStep,
                  false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Diag_BareLoopFastQ, hysteretic_exactargmax, Rule::kHysteretic,
                  UcbScale::kPerStep, false, FastQ::Argmax::kExact)
    ->Unit(benchmark::kMillisecond);

}  // namespace
