// Learning-loop benchmarks: environment steps per second of a training phase.
//
// Every benchmark runs one fresh phase of kEpisodes episodes per iteration (same seed each
// iteration, so every iteration does the same work) and reports
//   items_per_second = environment steps / s (one step = both agents act, the grid moves,
//                      both agents learn),
//   episodes/s       = episodes / s,
//   steps/episode    = the mean episode length of the phase (to compare like with like).
// The task is the spec's default: N = 8, goal 22, R1 = 1, R2 = 10, gamma 0.9, cap 100.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "saic/channel_model.h"
#include "saic/codebook.h"
#include "saic/environment.h"
#include "saic/learner.h"
#include "saic/rng.h"
#include "saic/runner.h"

namespace {

using saic::Codebook;
using saic::LearnerParams;
using saic::PhaseOptions;
using saic::PhaseRecord;
using saic::Rendezvous;
using saic::Rng;

constexpr std::int64_t kEpisodes = 20000;
constexpr std::uint64_t kSeed = 1;

const Rendezvous& Env() {
  static const Rendezvous env{saic::EnvironmentParams{}};
  return env;
}

// A valid 2-bit codebook: the cell index in four contiguous blocks (cell >> 4 for N = 8).
Codebook TwoBitCodebook(const Rendezvous& env) {
  Codebook cb;
  cb.bits = 2;
  cb.code.resize(static_cast<std::size_t>(env.num_cells()));
  for (int c = 0; c < env.num_cells(); ++c) cb.code[c] = c * 4 / env.num_cells();
  return cb;
}

PhaseOptions Options(int lanes) {
  PhaseOptions opt;
  opt.episodes = kEpisodes;
  opt.lanes = lanes;
  opt.seed = kSeed;
  opt.purpose = saic::HashName("bench");
  return opt;
}

void Report(benchmark::State& state, std::int64_t steps, std::int64_t episodes) {
  state.SetItemsProcessed(steps);
  state.counters["episodes/s"] =
      benchmark::Counter(static_cast<double>(episodes), benchmark::Counter::kIsRate);
  state.counters["steps/episode"] =
      episodes > 0 ? static_cast<double>(steps) / static_cast<double>(episodes) : 0.0;
}

// ---------------------------------------------------------------------------------------------
// The learner rules of the study.

enum class Rule { kUcb, kEpsilonGreedy, kHysteretic, kLenient };

LearnerParams RuleParams(Rule rule) {
  LearnerParams p;  // alpha 0.07, gamma 0.9, UCB c = 12.5, random ties
  p.gamma = Env().gamma();
  switch (rule) {
    case Rule::kUcb:
      break;
    case Rule::kEpsilonGreedy:
      p.exploration = saic::Exploration::kEpsilonGreedy;
      break;
    case Rule::kHysteretic:
      p.exploration = saic::Exploration::kEpsilonGreedy;
      p.update = saic::UpdateRule::kHysteretic;
      p.alpha = 0.2;
      p.hysteretic_beta = 0.005;
      break;
    case Rule::kLenient:
      p.exploration = saic::Exploration::kEpsilonGreedy;
      p.update = saic::UpdateRule::kLenient;
      break;
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// BM_BareLoop: the reference. The same task and the same algorithm as
// BM_Decentralized/egreedy (two independent epsilon-greedy Q-learners over (own cell, partner's
// 2-bit code = cell >> 4), epsilon 1 -> 0.01 linearly over 90% of the episodes, random ties,
// alpha 0.07, gamma 0.9, cap 100 with a bootstrap on truncation), written as one inlined loop
// over plain arrays with compile-time sizes.

constexpr int kBareCells = 64, kBareGoal = 21, kBareCodes = 4, kBareActions = 5, kBareCap = 100;

inline int BareGreedy(const double* row, Rng& rng) {
  int best = 0;
  double best_v = row[0];
  std::uint32_t ties = 1;
  for (int a = 1; a < kBareActions; ++a) {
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

inline int BareChoose(const double* row, double eps, Rng& rng) {
  if (rng.Uniform() < eps) return static_cast<int>(rng.Below(kBareActions));
  return BareGreedy(row, rng);
}

inline double BareMax(const double* row) {
  double m = row[0];
  for (int a = 1; a < kBareActions; ++a) m = row[a] > m ? row[a] : m;
  return m;
}

inline int BareStart(Rng& rng) {
  const int c = static_cast<int>(rng.Below(kBareCells - 1));
  return c >= kBareGoal ? c + 1 : c;
}

void BM_BareLoop(benchmark::State& state) {
  constexpr int n = 8;
  constexpr double alpha = 0.07, gamma = 0.9;
  std::array<int, kBareCells * kBareActions> next{};
  for (int c = 0; c < kBareCells; ++c) {
    const int x = c % n, y = c / n;
    next[c * 5 + 0] = x + 1 < n ? c + 1 : c;
    next[c * 5 + 1] = x > 0 ? c - 1 : c;
    next[c * 5 + 2] = y + 1 < n ? c + n : c;
    next[c * 5 + 3] = y > 0 ? c - n : c;
    next[c * 5 + 4] = c;
  }
  constexpr int kSize = kBareCells * kBareCodes * kBareActions;
  std::vector<double> table0(kSize), table1(kSize);
  std::int64_t steps = 0, episodes = 0;
  for (auto _ : state) {
    std::fill(table0.begin(), table0.end(), 0.0);
    std::fill(table1.begin(), table1.end(), 0.0);
    double* q0 = table0.data();
    double* q1 = table1.data();
    Rng env_rng = Rng::Stream(kSeed, 7, 0, 0);
    Rng rng0 = Rng::Stream(kSeed, 7, 1, 0), rng1 = Rng::Stream(kSeed, 7, 2, 0);
    const double horizon = 0.9 * static_cast<double>(kEpisodes);
    std::int64_t run_steps = 0;
    for (std::int64_t ep = 0; ep < kEpisodes; ++ep) {
      const double eps = 1.0 - 0.99 * std::min(1.0, static_cast<double>(ep) / horizon);
      int c0 = BareStart(env_rng), c1 = BareStart(env_rng);
      for (int t = 1;; ++t) {
        const int x0 = (c0 * kBareCodes + (c1 >> 4)) * kBareActions;
        const int x1 = (c1 * kBareCodes + (c0 >> 4)) * kBareActions;
        const int a0 = BareChoose(q0 + x0, eps, rng0);
        const int a1 = BareChoose(q1 + x1, eps, rng1);
        const int n0 = next[c0 * kBareActions + a0], n1 = next[c1 * kBareActions + a1];
        ++run_steps;
        const int arrived = (n0 == kBareGoal) + (n1 == kBareGoal);
        double& e0 = q0[x0 + a0];
        double& e1 = q1[x1 + a1];
        if (arrived > 0) {
          const double r = arrived == 2 ? 10.0 : 1.0;
          e0 += alpha * (r - e0);
          e1 += alpha * (r - e1);
          break;
        }
        const int y0 = (n0 * kBareCodes + (n1 >> 4)) * kBareActions;
        const int y1 = (n1 * kBareCodes + (n0 >> 4)) * kBareActions;
        e0 += alpha * (gamma * BareMax(q0 + y0) - e0);
        e1 += alpha * (gamma * BareMax(q1 + y1) - e1);
        c0 = n0;
        c1 = n1;
        if (t == kBareCap) break;
      }
    }
    benchmark::DoNotOptimize(q0);
    benchmark::DoNotOptimize(q1);
    benchmark::ClobberMemory();
    steps += run_steps;
    episodes += kEpisodes;
  }
  Report(state, steps, episodes);
}
BENCHMARK(BM_BareLoop)->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------------------------
// BM_Centralized: CentralizedTeam + RunPhase, default LearnerParams (UCB c = 12.5).

void BM_Centralized(benchmark::State& state) {
  const Rendezvous& env = Env();
  LearnerParams params;
  params.gamma = env.gamma();
  const PhaseOptions opt = Options(1);
  std::int64_t steps = 0, episodes = 0;
  for (auto _ : state) {
    saic::CentralizedTeam team(env, params, opt);
    const PhaseRecord rec = saic::RunPhase(env, team, opt);
    benchmark::DoNotOptimize(rec.lane_steps);
    benchmark::DoNotOptimize(team.learner().q_values().data());
    steps += rec.lane_steps;
    episodes += opt.episodes;
  }
  Report(state, steps, episodes);
}
BENCHMARK(BM_Centralized)->Unit(benchmark::kMillisecond);

// BM_CentralizedAgents/<K>/<epsilon>: the same phase for a team of K agents (8x8, goal 22: 5^K
// joint actions over 64^K joint states; K = 3's table, values and counts, is 0.5 GB), the team's
// construction (zeroing that table) left out of the time. epsilon 0: the default learner (UCB
// c = 12.5, alpha 0.07); epsilon 1: launch/configs/centralized3.pbtxt's (epsilon-greedy 1 ->
// 0.01 over 90 % of the episodes, alpha 1; without its epsilon_visits floor, which makes the
// episodes longer, not a step dearer), over 200k episodes so the table fills as it does;
// lanes 1 or 8 (with 8, the rows of eight successors are fetched at once).
void BM_CentralizedAgents(benchmark::State& state) {
  saic::EnvironmentParams ep;
  ep.agents = static_cast<int>(state.range(0));
  const Rendezvous env(ep);
  LearnerParams params;
  params.gamma = env.gamma();
  PhaseOptions opt = Options(static_cast<int>(state.range(2)));
  if (state.range(1) == 1) {
    params.alpha = 1.0;
    params.exploration = saic::Exploration::kEpsilonGreedy;
    opt.episodes = 200000;
  }
  std::int64_t steps = 0, episodes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto team = std::make_unique<saic::CentralizedTeam>(env, params, opt);
    state.ResumeTiming();
    const PhaseRecord rec = saic::RunPhase(env, *team, opt);
    benchmark::DoNotOptimize(rec.lane_steps);
    benchmark::DoNotOptimize(team->learner().q_values().data());
    steps += rec.lane_steps;
    episodes += opt.episodes;
    state.PauseTiming();
    team.reset();
    state.ResumeTiming();
  }
  Report(state, steps, episodes);
}
BENCHMARK(BM_CentralizedAgents)
    ->ArgNames({"agents", "epsilon", "lanes"})
    ->ArgsProduct({{2, 3}, {0, 1}, {1, 8}})
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------------------------
// BM_Decentralized/<rule>: DecentralizedTeam + RunPhase with the 2-bit codebook cell >> 4
// (nocomm: NoCommunicationCodebook, epsilon-greedy Q-learning).

void RunDecentralized(benchmark::State& state, const LearnerParams& params, bool nocomm,
                      int lanes) {
  const Rendezvous& env = Env();
  const Codebook cb = nocomm ? saic::NoCommunicationCodebook(env) : TwoBitCodebook(env);
  const std::array<Codebook, saic::kNumAgents> codebooks = {cb, cb};
  const PhaseOptions opt = Options(lanes);
  std::int64_t steps = 0, episodes = 0;
  for (auto _ : state) {
    saic::DecentralizedTeam team(env, codebooks, params, opt);
    const PhaseRecord rec = saic::RunPhase(env, team, opt);
    benchmark::DoNotOptimize(rec.lane_steps);
    benchmark::DoNotOptimize(team.learner(0).q_values().data());
    benchmark::DoNotOptimize(team.learner(1).q_values().data());
    steps += rec.lane_steps;
    episodes += opt.episodes;
  }
  Report(state, steps, episodes);
}

void BM_Decentralized(benchmark::State& state, Rule rule, bool nocomm) {
  RunDecentralized(state, RuleParams(rule), nocomm, 1);
}
BENCHMARK_CAPTURE(BM_Decentralized, ucb, Rule::kUcb, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Decentralized, egreedy, Rule::kEpsilonGreedy, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Decentralized, hysteretic, Rule::kHysteretic, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Decentralized, lenient, Rule::kLenient, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Decentralized, nocomm, Rule::kEpsilonGreedy, true)
    ->Unit(benchmark::kMillisecond);

// BM_Lanes/<L>: decentralized hysteretic with L lanes in lockstep.
void BM_Lanes(benchmark::State& state) {
  RunDecentralized(state, RuleParams(Rule::kHysteretic), false, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_Lanes)->Arg(1)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond);

}  // namespace
