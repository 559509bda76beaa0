#include "saic/learner.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <new>
#include <sstream>
#include <string>

namespace saic {
namespace {

// A table of this size or more (a centralized table at K = 3: 262144 joint states x 125 joint
// actions, 262 MB of values and as much of counts) is read at rows chosen by the task, far apart:
// with 4 KiB pages nearly every access walks the page table first. It asks the kernel for 2 MiB
// pages (transparent huge pages, madvise), where the kernel offers them; where not, nothing
// changes but the speed. The pages are requested before the table is first written.
constexpr std::size_t kHugePageTableBytes = std::size_t{32} << 20;

void AssignTable(std::vector<double>& v, std::size_t size, double value) {
  if (size * sizeof(double) >= kHugePageTableBytes) {
    std::vector<double>().swap(v);
    v.reserve(size);  // a fresh mapping of this size, not yet touched
    constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
    const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
    const std::uintptr_t from = (begin + kHuge - 1) & ~(kHuge - 1);
    const std::uintptr_t to = (begin + size * sizeof(double)) & ~(kHuge - 1);
    if (to > from) (void)madvise(reinterpret_cast<void*>(from), to - from, MADV_HUGEPAGE);
  }
  v.assign(size, value);
}

}  // namespace

std::size_t TableBytes(std::size_t entries, const LearnerParams& params) {
  std::size_t arrays = 2;  // values and visit counts
  if (params.exploration == Exploration::kUcb) ++arrays;
  if (params.update == UpdateRule::kLenient) ++arrays;  // a temperature or an update count each
  return entries * arrays * sizeof(double);
}

std::size_t PhysicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 0;
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(page);
}

void Validate(const LearnerParams& p) {
  std::ostringstream err;
  auto in01 = [](double v) { return v >= 0.0 && v <= 1.0; };
  if (!(p.alpha > 0.0 && p.alpha <= 1.0))
    err << "alpha " << p.alpha << " is outside (0,1]";
  else if (!(p.gamma >= 0.0 && p.gamma < 1.0))
    err << "gamma " << p.gamma << " is outside [0,1)";
  else if (!(p.ucb_c >= 0.0))
    err << "ucb_c " << p.ucb_c << " is negative";
  else if (!(p.count_init >= 0.0))
    err << "count_init " << p.count_init << " is negative";
  else if (!in01(p.epsilon_start))
    err << "epsilon_start " << p.epsilon_start << " is outside [0,1]";
  else if (!in01(p.epsilon_end))
    err << "epsilon_end " << p.epsilon_end << " is outside [0,1]";
  else if (!in01(p.epsilon_decay_fraction))
    err << "epsilon_decay_fraction " << p.epsilon_decay_fraction << " is outside [0,1]";
  else if (!(p.epsilon_visits >= 0.0 && std::isfinite(p.epsilon_visits)))
    err << "epsilon_visits " << p.epsilon_visits << " must be finite and >= 0";
  else if (!in01(p.greedy_tail_fraction))
    err << "greedy_tail_fraction " << p.greedy_tail_fraction << " is outside [0,1]";
  else if (!(p.hysteretic_beta >= 0.0 && p.hysteretic_beta <= 1.0))
    err << "hysteretic_beta " << p.hysteretic_beta << " is outside [0,1]";
  else if (!(p.lenient_k >= 0.0))
    err << "lenient_k " << p.lenient_k << " is negative";
  else if (!(p.lenient_t_max >= 0.0))
    err << "lenient_t_max " << p.lenient_t_max << " is negative";
  else if (!in01(p.lenient_decay))
    err << "lenient_decay " << p.lenient_decay << " is outside [0,1]";
  else if (p.stuck_steps < 0)
    err << "stuck_steps " << p.stuck_steps << " is negative";
  if (!err.str().empty()) throw InputError(err.str());
}

TabularQ::TabularQ(int num_states, int num_actions, const LearnerParams& params,
                   std::int64_t phase_episodes)
    : num_states_(num_states),
      num_actions_(num_actions),
      params_(params),
      phase_episodes_(phase_episodes) {
  Validate(params_);
  SAIC_CHECK_GT(num_states, 0);
  SAIC_CHECK_GT(num_actions, 0);
  SAIC_CHECK_GE(phase_episodes, 1);
  const auto tail = static_cast<std::int64_t>(
      std::llround(params_.greedy_tail_fraction * static_cast<double>(phase_episodes_)));
  greedy_from_ = params_.greedy_tail_fraction > 0.0 ? phase_episodes_ - tail
                                                    : std::numeric_limits<std::int64_t>::max();
  if (params_.exploration == Exploration::kGreedy) greedy_from_ = 0;
  const std::size_t size = static_cast<std::size_t>(num_states) * num_actions;
  const std::size_t bytes = TableBytes(size, params_), memory = PhysicalMemoryBytes();
  const auto too_large = [&](const std::string& than) {
    return InputError("a Q-table of " + std::to_string(num_states) + " states x " +
                      std::to_string(num_actions) + " actions needs " +
                      std::to_string(bytes >> 20) + " MiB, " + than);
  };
  if (memory > 0 && bytes > memory)
    throw too_large("more than this machine's " + std::to_string(memory >> 20) + " MiB of memory");
  try {
    AssignTable(q_, size, params_.q_init);
    AssignTable(n_, size, params_.count_init);
    large_ = size * sizeof(double) >= kHugePageTableBytes;
    ucb_ = params_.exploration == Exploration::kUcb;
    if (ucb_)
      AssignTable(inv_sqrt_n_, size,
                  params_.count_init > 0.0 ? 1.0 / std::sqrt(params_.count_init)
                                           : std::numeric_limits<double>::infinity());
    if (params_.update == UpdateRule::kLenient) AllocateLeniency(size);
    if (params_.exploration == Exploration::kEpsilonGreedy && params_.epsilon_visits > 0.0)
      state_n_.assign(static_cast<std::size_t>(num_states), 0.0);
  } catch (const std::bad_alloc&) {
    throw too_large("more than this process could allocate");
  }
}

void TabularQ::AllocateLeniency(std::size_t size) {
  constexpr std::size_t kMaxTable = 1 << 20;
  double temp = params_.lenient_t_max;
  std::vector<double> table;
  while (table.size() < kMaxTable) {
    const double leniency = 1.0 - std::exp(-params_.lenient_k * temp);
    if (leniency == 0.0) break;
    table.push_back(leniency);
    temp *= params_.lenient_decay;
  }
  if (table.size() < kMaxTable) {
    leniency_table_ = std::move(table);
    lenient_updates_.assign(size, 0);
    use_leniency_table_ = true;
  } else {
    temperature_.assign(size, params_.lenient_t_max);
  }
}

double TabularQ::Epsilon(std::int64_t episode) const {
  const double horizon = params_.epsilon_decay_fraction * static_cast<double>(phase_episodes_);
  if (horizon <= 0.0) return params_.epsilon_end;
  const double f = std::min(1.0, static_cast<double>(episode) / horizon);
  return params_.epsilon_start + (params_.epsilon_end - params_.epsilon_start) * f;
}

void TabularQ::RefillUcbScale() {
  scale_from_ = t_;
  scale_to_ = t_ + kScaleBlock;
  for (int k = 0; k < kScaleBlock; ++k) {
    const std::int64_t t = params_.ucb_log_t_plus_one ? t_ + k + 1 : t_ + k;
    scale_block_[static_cast<std::size_t>(k)] =
        params_.ucb_c * std::sqrt(std::log(static_cast<double>(t)));
  }
}

TabularQ::Snapshot TabularQ::snapshot() const {
  // (UCB's 1/sqrt(N) is not kept: it is recomputed from N, the same values bit for bit)
  return {t_, q_, n_, temperature_, lenient_updates_};
}

void TabularQ::Restore(const Snapshot& s) {
  auto same = [](const char* what, std::size_t got, std::size_t want) {
    if (got != want)
      throw InputError(std::string("learner state: ") + what + " has " + std::to_string(got) +
                       " entries, the table " + std::to_string(want));
  };
  same("q", s.q.size(), q_.size());
  same("visit counts", s.n.size(), n_.size());
  same("temperatures", s.temperature.size(), temperature_.size());
  same("lenient updates", s.lenient_updates.size(), lenient_updates_.size());
  if (s.t < 0)
    throw InputError("learner state: step count " + std::to_string(s.t) + " is negative");
  auto bad = [](const char* what, std::size_t k, double v, const char* rule) {
    throw InputError(std::string("learner state: ") + what + "[" + std::to_string(k) + "] is " +
                     std::to_string(v) + ", " + rule);
  };
  for (std::size_t k = 0; k < s.q.size(); ++k)
    if (!std::isfinite(s.q[k])) bad("q", k, s.q[k], "not a finite number");
  for (std::size_t k = 0; k < s.n.size(); ++k)
    if (!(std::isfinite(s.n[k]) && s.n[k] >= params_.count_init))
      bad("visit count", k, s.n[k], "not a finite count >= count_init");
  for (std::size_t k = 0; k < s.temperature.size(); ++k)
    if (!(s.temperature[k] >= 0.0 && s.temperature[k] <= params_.lenient_t_max))
      bad("temperature", k, s.temperature[k], "outside [0, lenient_t_max]");
  for (std::size_t k = 0; k < s.lenient_updates.size(); ++k)
    if (s.lenient_updates[k] > leniency_table_.size())
      bad("lenient updates", k, s.lenient_updates[k], "more than the leniency table has");
  t_ = s.t;
  q_ = s.q;
  n_ = s.n;
  for (std::size_t i = 0; i < inv_sqrt_n_.size(); ++i) inv_sqrt_n_[i] = 1.0 / std::sqrt(n_[i]);
  // The updates from each state: its row's counts less their start (integers in doubles, so
  // exact in any order).
  for (std::size_t x = 0; x < state_n_.size(); ++x) {
    double sum = 0.0;
    for (int a = 0; a < num_actions_; ++a) sum += n_[Index(static_cast<int>(x), a)];
    state_n_[x] = sum - params_.count_init * num_actions_;
  }
  temperature_ = s.temperature;
  lenient_updates_ = s.lenient_updates;
  eps_episode_ = -1;  // the caches: recomputed from the state, the same values bit for bit
  scale_from_ = scale_to_ = 0;
}

void TabularQ::SetToRowMedian(int x, int a) {
  std::vector<double> row(q_.begin() + static_cast<std::ptrdiff_t>(Index(x, 0)),
                          q_.begin() + static_cast<std::ptrdiff_t>(Index(x, 0) + num_actions_));
  std::sort(row.begin(), row.end());
  const std::size_t n = row.size();
  q_[Index(x, a)] = n % 2 ? row[n / 2] : 0.5 * (row[n / 2 - 1] + row[n / 2]);
}

void TabularQ::set_q_values(const std::vector<double>& q) {
  SAIC_CHECK_EQ(q.size(), q_.size());
  q_ = q;
}

std::vector<int> TabularQ::GreedyPolicy(Rng& rng) const {
  std::vector<int> policy(static_cast<std::size_t>(num_states_));
  for (int x = 0; x < num_states_; ++x) policy[x] = Greedy(x, rng);
  return policy;
}

}  // namespace saic
