// Tabular Q-learning with the exploration and update rules the study compares.
//
// Update (Watkins): Q(x,a) += alpha * (r + gamma * max_a' Q(x',a') - Q(x,a)), the bootstrap
// dropped on a terminal step (rendezvous-spec.md section 3). Rules, chosen per phase:
//  - exploration UCB (Sutton & Barto 2018, section 2.7): argmax_a Q + c sqrt(ln t / N(x,a)),
//    t = this learner's step count, an untried action wins; optionally the authors' variant
//    with ln(t + 1) and visit counts starting at count_init;
//  - exploration epsilon-greedy, epsilon decaying linearly from epsilon_start to epsilon_end
//    over the first epsilon_decay_fraction of the phase's episodes; with epsilon_visits V > 0,
//    at least min(1, V / n) in a state left n times so far, so a state the greedy policy
//    rarely reaches is explored there whenever it is reached (a count-based floor in the spirit
//    of GLIE schedules, Singh et al. 2000: each state's epsilon still goes to 0 as it is visited);
//  - a greedy tail: the last greedy_tail_fraction of the episodes act greedily (still learning);
//  - update hysteretic (Matignon, Laurent & Le Fort-Piat 2007): rate alpha on positive TD
//    errors, beta on negative ones;
//  - update lenient (Panait, Sullivan & Luke 2006; Wei & Luke 2016): each (x,a) has a
//    temperature T, decayed by lenient_decay on each visit; a negative TD error is applied only
//    when a uniform draw exceeds the leniency 1 - exp(-lenient_k * T).
// Ties (untried actions, UCB scores, the greedy argmax) are broken uniformly at random with the
// caller's RNG, or by the lowest index when ties == kLowestIndex (kept for the study: it makes
// symmetric agents miscoordinate, spec section 6).
//
// The per-step interface (Act / Update) is header-inline: the in-process runner and the DDS
// agents call the same code, and the hot loop compiles to plain table arithmetic.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "saic/check.h"
#include "saic/rng.h"

namespace saic {

enum class Exploration { kUcb, kEpsilonGreedy, kGreedy };
enum class UpdateRule { kQLearning, kHysteretic, kLenient };
enum class TieBreak { kRandom, kLowestIndex };
// What a learner learns from: the task's reward, or (kArrivals, K > 2 agents) a reward that
// grows with the agents that arrive together, ShapedReward below; kOwnArrivals the same for
// the agents on the goal, the task's reward for the others. J is always the task's.
enum class RewardShaping { kNone, kArrivals, kOwnArrivals };

struct LearnerParams {
  double alpha = 0.07;
  double gamma = 0.9;  // set from the environment
  double q_init = 0.0;
  Exploration exploration = Exploration::kUcb;
  double ucb_c = 12.5;
  double count_init = 0.0;          // authors: 0.001 (then no action is "untried")
  bool ucb_log_t_plus_one = false;  // authors: ln(t + 1)
  double epsilon_start = 1.0;
  double epsilon_end = 0.01;
  double epsilon_decay_fraction = 0.9;
  double epsilon_visits = 0.0;        // V: epsilon >= min(1, V / visits of the state); 0 = off
  double greedy_tail_fraction = 0.0;  // authors' centralized phase: 0.1
  UpdateRule update = UpdateRule::kQLearning;
  double hysteretic_beta = 0.005;
  double lenient_k = 2.0;
  double lenient_t_max = 1.0;
  double lenient_decay = 0.995;
  TieBreak ties = TieBreak::kRandom;
  int stuck_steps = 0;  // authors: end an episode when nobody moved this many steps (0 = off)
  RewardShaping shaping = RewardShaping::kNone;
};

// The reward a learner with `shaping` learns from, for a step of a team of `agents` on which
// `arrived` reached the goal and the task paid `reward`: with kArrivals and 0 < arrived <
// agents, R1 (R2/R1)^((arrived-1)/(agents-1)) (geometric between R1, one arrives, and R2, all
// do: after ESAIC's decentralized phase, whose training reward grows with the agents that
// arrive together); otherwise `reward`. For two agents it is always `reward`. With
// kOwnArrivals it is that for an agent on the goal (`on_goal`) and `reward` for the others:
// under ARRIVALS an agent far away learns that any move of its own is worth the others'
// partial arrival (R1 10^(2/3) = 4.64 with three of four), more than coming (R2 gamma^(d-1) for
// d > 8), and an optimistic learner then never comes.
inline double ShapedReward(RewardShaping shaping, double reward, int arrived, int agents,
                           double reward_one, double reward_both, bool on_goal = true) {
  if (shaping == RewardShaping::kNone || agents <= 2 || arrived <= 0 || arrived >= agents ||
      (shaping == RewardShaping::kOwnArrivals && !on_goal))
    return reward;
  return reward_one * std::pow(reward_both / reward_one,
                               static_cast<double>(arrived - 1) / static_cast<double>(agents - 1));
}

// Throws InputError naming the parameter if it is out of range.
void Validate(const LearnerParams& p);

// The memory of a TabularQ of `entries` (states x actions) with `params`: its values, visit
// counts and the arrays its rules add. A table larger than the machine's physical memory
// (PhysicalMemoryBytes, 0 where unknown) is refused with an InputError that gives the sizes,
// and so is one the allocator refuses: K = 4 on 8 x 8 has 16.7 M joint states x 625 joint
// actions, 250 GB for a centralized table.
std::size_t TableBytes(std::size_t entries, const LearnerParams& params);
std::size_t PhysicalMemoryBytes();

class TabularQ {
 public:
  TabularQ(int num_states, int num_actions, const LearnerParams& params,
           std::int64_t phase_episodes);

  int num_states() const { return num_states_; }
  int num_actions() const { return num_actions_; }
  const LearnerParams& params() const { return params_; }
  std::int64_t steps() const { return t_; }

  // Chooses an action in state x during episode `episode` (0-based) of the phase; counts a step.
  inline int Act(int x, std::int64_t episode, Rng& rng);

  // Learns from (x, a, r, x'); `terminal` drops the bootstrap.
  inline void Update(int x, int a, double r, int x_next, bool terminal, Rng& rng);

  // The greedy action (ties by rule with rng).
  inline int Greedy(int x, Rng& rng) const;
  inline double MaxQ(int x) const;

  // Hints for a table too large for any cache (a centralized table at K = 3; nothing otherwise):
  // row x, which the next Update's bootstrap and the next Act read, and the count of (x, a),
  // which the next Update writes, are fetched ahead, so their misses overlap.
  inline void PrefetchRow(int x) const;
  inline void PrefetchEntry(int x, int a) const;

  // The authors' stuck-episode rule: Q(x,a) becomes the median of row x.
  void SetToRowMedian(int x, int a);

  double q(int x, int a) const { return q_[Index(x, a)]; }
  double visits(int x, int a) const { return n_[Index(x, a)]; }
  // The updates made from state x so far (kept only with epsilon_visits > 0; else 0).
  double state_visits(int x) const {
    return state_n_.empty() ? 0.0 : state_n_[static_cast<std::size_t>(x)];
  }
  const std::vector<double>& q_values() const { return q_; }
  const std::vector<double>& visit_counts() const { return n_; }
  void set_q_values(const std::vector<double>& q);

  // Extracts the deterministic greedy policy once, ties broken by rng (row-major order).
  std::vector<int> GreedyPolicy(Rng& rng) const;

  // Everything that changes while the table learns (a checkpoint); the caches (UCB's
  // 1/sqrt(N) and the state visits, functions of N) are rebuilt.
  struct Snapshot {
    std::int64_t t = 0;
    std::vector<double> q, n, temperature;
    std::vector<std::uint32_t> lenient_updates;
  };
  Snapshot snapshot() const;
  // Throws InputError when the snapshot is of a table of another shape or rule.
  void Restore(const Snapshot& s);

 private:
  std::size_t Index(int x, int a) const { return static_cast<std::size_t>(x) * num_actions_ + a; }
  // Exploration mode for an episode of the phase.
  bool GreedyEpisode(std::int64_t episode) const { return episode >= greedy_from_; }
  double Epsilon(std::int64_t episode) const;
  // Epsilon of the episode, computed once per episode instead of once per step.
  double EpsilonCached(std::int64_t episode) {
    if (episode != eps_episode_) {
      eps_episode_ = episode;
      eps_ = Epsilon(episode);
    }
    return eps_;
  }
  // ucb_c * sqrt(ln t) (or ln(t + 1)) for t = t_, taken from a block computed ahead, so the
  // log and the sqrt leave the critical path of Act (the same values bit for bit).
  double UcbScale() {
    if (t_ >= scale_to_ || t_ < scale_from_) RefillUcbScale();
    return scale_block_[static_cast<std::size_t>(t_ - scale_from_)];
  }
  void RefillUcbScale();
  // Lenient learning's per-entry state: a table of leniencies by update count where it is
  // short enough, else a temperature per entry.
  void AllocateLeniency(std::size_t size);
  // The argmax over row[0..N) if TabularQ's running reservoir would draw nothing (no row[a]
  // equals the maximum of row[0..a)), or with lowest-index ties; else -1. Branch-free.
  template <int N>
  int FastArgmax(const double* row) const;
  int TryFastArgmax(const double* row) const;
  inline int ReservoirArgmax(const double* v, Rng& rng) const;

  int num_states_;
  int num_actions_;
  LearnerParams params_;
  std::int64_t phase_episodes_;
  std::int64_t greedy_from_;
  std::int64_t t_ = 0;
  std::vector<double> q_;
  std::vector<double> n_;
  std::vector<double> inv_sqrt_n_;      // 1/sqrt(N), UCB only: +inf while N = 0 (count_init 0)
  std::vector<double> state_n_;         // updates from each state, epsilon_visits > 0 only
  std::vector<double> temperature_;     // lenient, when the table would be too long
  std::vector<double> leniency_table_;  // lenient: leniency by the number of updates so far
  std::vector<std::uint32_t> lenient_updates_;
  bool use_leniency_table_ = false;
  bool ucb_ = false;
  bool large_ = false;  // the table's values outgrow the caches: prefetch
  std::int64_t eps_episode_ = -1;
  double eps_ = 0.0;
  static constexpr int kScaleBlock = 256;
  std::int64_t scale_from_ = 0, scale_to_ = 0;
  std::array<double, kScaleBlock> scale_block_{};
};

// ---------------------------------------------------------------------------------------------

template <int N>
int TabularQ::FastArgmax(const double* row) const {
  double m = row[0];
  unsigned tie = 0;
  for (int a = 1; a < N; ++a) {
    tie |= static_cast<unsigned>(row[a] == m);
    m = row[a] > m ? row[a] : m;
  }
  std::uint32_t at = 0;
  for (int a = 0; a < N; ++a) at |= static_cast<std::uint32_t>(row[a] == m) << a;
  return tie == 0 || params_.ties == TieBreak::kLowestIndex ? std::countr_zero(at) : -1;
}

inline int TabularQ::TryFastArgmax(const double* row) const {
  if (num_actions_ == 5) return FastArgmax<5>(row);
  if (num_actions_ == 25) return FastArgmax<25>(row);
  return -1;
}

// The running reservoir over v[0..num_actions): ties uniform with rng (or the lowest index).
inline int TabularQ::ReservoirArgmax(const double* v, Rng& rng) const {
  int best = 0;
  double best_v = v[0];
  int ties = 1;
  for (int a = 1; a < num_actions_; ++a) {
    if (v[a] > best_v) {
      best_v = v[a];
      best = a;
      ties = 1;
    } else if (v[a] == best_v && params_.ties == TieBreak::kRandom) {
      ++ties;
      if (rng.Below(static_cast<std::uint32_t>(ties)) == 0) best = a;
    }
  }
  return best;
}

inline int TabularQ::Greedy(int x, Rng& rng) const {
  const double* row = &q_[Index(x, 0)];
  const int fast = TryFastArgmax(row);
  return fast >= 0 ? fast : ReservoirArgmax(row, rng);
}

inline double TabularQ::MaxQ(int x) const {
  const double* row = &q_[Index(x, 0)];
  if (num_actions_ < 8) {
    double m = row[0];
    for (int a = 1; a < num_actions_; ++a) m = row[a] > m ? row[a] : m;
    return m;
  }
  // Four running maxima over interleaved entries, combined at the end: the same maximum (a
  // maximum is exact, whatever the order; +0 and -0 may swap, which no target can tell), without
  // one chain of dependent compares the whole row long.
  double m0 = row[0], m1 = row[1], m2 = row[2], m3 = row[3];
  int a = 4;
  for (; a + 4 <= num_actions_; a += 4) {
    m0 = row[a] > m0 ? row[a] : m0;
    m1 = row[a + 1] > m1 ? row[a + 1] : m1;
    m2 = row[a + 2] > m2 ? row[a + 2] : m2;
    m3 = row[a + 3] > m3 ? row[a + 3] : m3;
  }
  for (; a < num_actions_; ++a) m0 = row[a] > m0 ? row[a] : m0;
  m0 = m1 > m0 ? m1 : m0;
  m2 = m3 > m2 ? m3 : m2;
  return m2 > m0 ? m2 : m0;
}

inline void TabularQ::PrefetchRow(int x) const {
  if (!large_) return;
  constexpr std::size_t kLine = 64 / sizeof(double);
  const std::size_t from = Index(x, 0), to = from + static_cast<std::size_t>(num_actions_);
  for (std::size_t i = from; i < to; i += kLine) __builtin_prefetch(&q_[i], 0, 3);
  __builtin_prefetch(&q_[to - 1], 0, 3);  // the row's last line, where it starts mid-line
  if (!ucb_) return;
  for (std::size_t i = from; i < to; i += kLine) __builtin_prefetch(&inv_sqrt_n_[i], 0, 3);
  __builtin_prefetch(&inv_sqrt_n_[to - 1], 0, 3);
}

inline void TabularQ::PrefetchEntry(int x, int a) const {
  if (large_) __builtin_prefetch(&n_[Index(x, a)], 1, 3);
}

inline int TabularQ::Act(int x, std::int64_t episode, Rng& rng) {
  ++t_;
  if (GreedyEpisode(episode)) return Greedy(x, rng);
  switch (params_.exploration) {
    case Exploration::kGreedy:
      return Greedy(x, rng);
    case Exploration::kEpsilonGreedy: {
      double eps = EpsilonCached(episode);
      if (!state_n_.empty()) {
        const double n = state_n_[static_cast<std::size_t>(x)], v = params_.epsilon_visits;
        eps = std::max(eps, n <= v ? 1.0 : v / n);
      }
      if (rng.Uniform() < eps)
        return static_cast<int>(rng.Below(static_cast<std::uint32_t>(num_actions_)));
      return Greedy(x, rng);
    }
    case Exploration::kUcb:
      break;
  }
  const double scale = UcbScale();
  const double* row = &q_[Index(x, 0)];
  const double* inv = &inv_sqrt_n_[Index(x, 0)];
  // An untried action has 1/sqrt(N) = +inf, so its score is +inf when scale > 0. scale is 0
  // only at t = 1 with ln t or when c = 0: then the scores are computed from N as before.
  constexpr int kMaxFast = 128;  // 5^3 joint actions of three agents
  if (scale > 0.0 && num_actions_ <= kMaxFast) {
    double v[kMaxFast];
    for (int a = 0; a < num_actions_; ++a) v[a] = row[a] + scale * inv[a];
    const int fast = TryFastArgmax(v);
    return fast >= 0 ? fast : ReservoirArgmax(v, rng);
  }
  const double* n = &n_[Index(x, 0)];
  int best = 0;
  double best_v = -std::numeric_limits<double>::infinity();
  int ties = 0;
  for (int a = 0; a < num_actions_; ++a) {
    const double v =
        n[a] == 0.0 ? std::numeric_limits<double>::infinity() : row[a] + scale * inv[a];
    if (v > best_v) {
      best_v = v;
      best = a;
      ties = 1;
    } else if (v == best_v && params_.ties == TieBreak::kRandom) {
      ++ties;
      if (rng.Below(static_cast<std::uint32_t>(ties)) == 0) best = a;
    }
  }
  return best;
}

inline void TabularQ::Update(int x, int a, double r, int x_next, bool terminal, Rng& rng) {
  const std::size_t i = Index(x, a);
  n_[i] += 1.0;
  if (ucb_) inv_sqrt_n_[i] = 1.0 / std::sqrt(n_[i]);
  if (!state_n_.empty()) state_n_[static_cast<std::size_t>(x)] += 1.0;
  const double target = terminal ? r : r + params_.gamma * MaxQ(x_next);
  const double delta = target - q_[i];
  switch (params_.update) {
    case UpdateRule::kQLearning:
      q_[i] += params_.alpha * delta;
      break;
    case UpdateRule::kHysteretic: {
      // Both rates in registers first: the select then compiles to a blend, not a branch on
      // the sign of delta (unpredictable under hysteretic learning).
      const double up = params_.alpha, down = params_.hysteretic_beta;
      q_[i] += (delta >= 0.0 ? up : down) * delta;
      break;
    }
    case UpdateRule::kLenient: {
      // The leniency of the m-th update of (x,a) is 1 - exp(-k T_m), T_m = T_max decay^m by
      // repeated multiplication; a table of it (built by the same multiplications, so the same
      // doubles) replaces the exp. It ends at the first exact 0, after which all are 0.
      double leniency;
      if (use_leniency_table_) {
        std::uint32_t& m = lenient_updates_[i];
        const bool in_table = m < leniency_table_.size();
        leniency = in_table ? leniency_table_[m] : 0.0;
        m += in_table;
      } else {
        const double temp = temperature_[i];
        temperature_[i] = temp * params_.lenient_decay;
        leniency = 1.0 - std::exp(-params_.lenient_k * temp);
      }
      if (delta >= 0.0 || rng.Uniform() >= leniency) q_[i] += params_.alpha * delta;
      break;
    }
  }
}

}  // namespace saic
