#include "lab.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "plot.h"
#include "saic/ceilings.h"
#include "saic/check.h"
#include "saic/files.h"
#include "saic/joint.h"

namespace saic::lab {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void MakeDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create the output folder: " + ec.message());
  for (const auto& f : RemoveStaleTemporaries(dir))
    spdlog::info("removed {}, a write cut short", f);
}

// Runs tasks on `threads` threads; each task writes only its own result slot, so the outcome
// does not depend on the thread count. Shows progress on stderr.
void ParallelFor(std::size_t n, int threads, const std::string& what, bool quiet,
                 const std::function<void(std::size_t)>& task) {
  std::atomic<std::size_t> next{0}, done{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    while (true) {
      const std::size_t i = next++;
      if (i >= n) return;
      try {
        task(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
      ++done;
    }
  };
  const auto start = Clock::now();
  std::vector<std::thread> pool;
  const int t = std::max(1, std::min<int>(threads, static_cast<int>(n)));
  for (int k = 0; k < t; ++k) pool.emplace_back(worker);
  const bool tty = ::isatty(2);
  auto last_log = start;
  while (done < n && !error) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (quiet) continue;
    const double s = std::chrono::duration<double>(Clock::now() - start).count();
    const std::size_t d = done;
    const double eta = d > 0 ? s * static_cast<double>(n - d) / static_cast<double>(d) : 0.0;
    if (tty) {
      std::fprintf(stderr, "\r%s: %zu/%zu done, %.1f s elapsed, ~%.0f s left   ", what.c_str(), d,
                   n, s, eta);
      std::fflush(stderr);
    } else if (Clock::now() - last_log > std::chrono::seconds(10)) {
      last_log = Clock::now();
      spdlog::info("{}: {}/{} done, {:.1f} s elapsed", what, d, n, s);
    }
  }
  for (auto& th : pool) th.join();
  if (tty && !quiet) std::fprintf(stderr, "\r%s: %zu/%zu done%30s\n", what.c_str(), n, n, "");
  if (error) std::rethrow_exception(error);
}

Progress EpisodeProgress(const std::string& what, std::int64_t total) {
  auto start = std::make_shared<Clock::time_point>(Clock::now());
  const bool tty = ::isatty(2);
  return [what, total, start, tty](std::int64_t finished) {
    if (finished % 20000 != 0 && finished != total) return;
    const double s = std::chrono::duration<double>(Clock::now() - *start).count();
    if (tty)
      std::fprintf(stderr, "\r%s: episode %lld/%lld (%.1f s)%s", what.c_str(),
                   static_cast<long long>(finished), static_cast<long long>(total), s,
                   finished == total ? "\n" : "   ");
    else if (finished % 100000 == 0 || finished == total)
      spdlog::info("{}: episode {}/{} ({:.1f} s)", what, finished, total, s);
  };
}

struct Row {
  Scheme scheme = Scheme::kCentralized;
  int bits = 0;
  std::uint64_t seed = 0;
  double objective = 0.0;
  double training = 0.0;
};

struct Stats {
  double mean = 0, sd = 0, min = 0, max = 0;
  int n = 0;
};
Stats StatsOf(const std::vector<double>& v) {
  Stats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  for (double x : v) s.mean += x;
  s.mean /= s.n;
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = s.n > 1 ? std::sqrt(s.sd / (s.n - 1)) : 0.0;
  return s;
}

}  // namespace

std::vector<int> ParseWidths(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    std::size_t used = 0;
    int v = -1;
    try {
      v = std::stoi(part, &used);
    } catch (...) {
      used = 0;
    }
    if (part.empty() || used != part.size())
      throw InputError("--bits: " + Shown(text) + " is not a width or a width per sender (0,2)");
    if (v < 0 || v > 16) throw InputError("--bits: " + std::to_string(v) + " is outside 0..16");
    out.push_back(v);
  }
  if (out.empty() || text.back() == ',')
    throw InputError("--bits: " + Shown(text) + " is not a width or a width per sender (0,2)");
  if (out.size() == 1 && out[0] == 0)
    throw InputError("--bits: 0 for every sender: that is the scheme nocomm");
  return out;
}

std::vector<int> ParseBits(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string part;
  auto number = [&](const std::string& s) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(s, &used);
    } catch (...) {
      used = 0;
    }
    if (used != s.size() || s.empty())
      throw InputError("--bits: '" + text + "' is not a bit width, a range like 1-6 or a list");
    if (v < 1 || v > 16) throw InputError("--bits: " + std::to_string(v) + " is outside 1..16");
    return v;
  };
  while (std::getline(ss, part, ',')) {
    const auto dash = part.find('-');
    if (dash == std::string::npos) {
      out.push_back(number(part));
    } else {
      const int a = number(part.substr(0, dash)), b = number(part.substr(dash + 1));
      if (a > b) throw InputError("--bits: range " + part + " is empty");
      for (int v = a; v <= b; ++v) out.push_back(v);
    }
  }
  if (out.empty()) throw InputError("--bits: no bit width given");
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<Scheme> ParseSchemes(const std::string& text) {
  std::vector<Scheme> out;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    const auto s = ParseScheme(part);
    if (!s) {
      std::string names;
      for (Scheme k : kAllSchemes) names += (names.empty() ? "" : ", ") + SchemeName(k);
      throw InputError("--schemes: unknown scheme '" + part + "' (known: " + names + ")");
    }
    if (std::find(out.begin(), out.end(), *s) == out.end()) out.push_back(*s);
  }
  if (out.empty()) throw InputError("--schemes: no scheme given");
  // Fixed order, whatever the command line's order.
  std::vector<Scheme> ordered;
  for (Scheme k : kAllSchemes)
    if (std::find(out.begin(), out.end(), k) != out.end()) ordered.push_back(k);
  return ordered;
}

std::vector<double> ParseProbabilities(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(part, &used);
    } catch (...) {
      used = 0;
    }
    if (part.empty() || used != part.size())
      throw InputError(option + ": '" + part + "' is not a probability (a list like 0,0.05,0.1)");
    if (!(v >= 0.0 && v <= 1.0)) throw InputError(option + ": " + part + " is outside [0,1]");
    out.push_back(v);
  }
  if (out.empty()) throw InputError(option + ": no probability given");
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

int Optimum(const ExperimentParams& params) {
  const Rendezvous env(params.environment);
  // Value iteration where it fits (saic/evaluation.h); beyond that J* is the closed form's.
  const bool fits = ValueIterationBytes(env) <= kValueIterationMaxBytes;
  double vi_optimum = 0.0;
  if (fits) {
    const auto start = Clock::now();
    const ValueIterationResult vi = ValueIteration(env);
    spdlog::info("value iteration: {} sweeps over {} joint states in {:.3f} s", vi.iterations,
                 env.num_joint_states(),
                 std::chrono::duration<double>(Clock::now() - start).count());
    vi_optimum = vi.optimum;
    std::printf("value_iteration %.9f\n", vi.optimum);
  } else {
    std::printf("value_iteration none (%d joint states x %d joint actions: %zu MiB, over %zu)\n",
                env.num_joint_states(), env.num_joint_actions(), ValueIterationBytes(env) >> 20,
                kValueIterationMaxBytes >> 20);
  }
  // The closed form holds only for moves that never slip.
  const double closed = env.slip() > 0.0 ? 0.0 : env.ClosedFormOptimum();
  if (env.slip() > 0.0)
    std::printf("closed_form none (moves slip)\n");
  else
    std::printf("closed_form %.9f\n", closed);
  std::printf("grid %d goal %d gamma %g R1 %g R2 %g slip %g agents %d\n", env.grid(),
              env.goal() + 1, env.gamma(), params.environment.reward_one,
              params.environment.reward_both, env.slip(), env.agents());
  if (env.slip() > 0.0) {
    if (fits) return 0;
    spdlog::error(
        "no J*: value iteration does not fit, and the closed form needs moves that "
        "never slip");
    return 2;
  }
  return !fits || std::abs(vi_optimum - closed) < 1e-9 ? 0 : 1;
}

namespace {

// The phase-1 runs (centralized, full information) that a study's plans need, once per seed and
// task: the run's own or, with ESAIC's shortcut, the 2-agent task whose phases make the codebooks
// (PlannedPhase::agents). Every plan of a seed shares them (the same phase, the same streams), so
// each runs once, in the task the plan runs it in, as `saic-lab train` would.
class Phase1Runs {
 public:
  // Seeds first_seed .. first_seed + seeds - 1, by index 0 .. seeds - 1.
  Phase1Runs(const Experiment& ex, int seeds, std::uint64_t first_seed = 1)
      : ex_(ex), first_seed_(first_seed), runs_(static_cast<std::size_t>(seeds)) {}

  // Marks the phase-1 runs `plan` has, for every seed.
  void Need(const Plan& plan) {
    for (const PlannedPhase& phase : plan.phases)
      if (phase.kind == PhaseKind::kCentralized || phase.kind == PhaseKind::kFullInformation)
        need_[Slot(phase.kind, Pair(phase))] = true;
  }
  // The run's own centralized phase, whether a plan has it or not (a normalization).
  void NeedOwnCentralized() { need_[Slot(PhaseKind::kCentralized, false)] = true; }

  void Run(int threads, bool quiet) {
    std::vector<std::pair<std::size_t, int>> tasks;  // (seed index, slot)
    for (std::size_t s = 0; s < runs_.size(); ++s)
      for (int slot = 0; slot < kSlots; ++slot)
        if (need_[slot]) tasks.push_back({s, slot});
    // One run alone (saic-lab map, ceilings at one seed) shows its episodes, as train does; several
    // show how many are done.
    const bool one = tasks.size() == 1 && !quiet;
    const auto run = [&](std::size_t i) {
      const auto [s, slot] = tasks[i];
      const std::uint64_t seed = first_seed_ + s;
      const Experiment& task = slot % 2 == 1 ? ex_.codebook_task() : ex_;
      const std::string what = slot < 2 ? "centralized" : "full information";
      const saic::Progress progress =
          one ? EpisodeProgress(what, task.params().episodes) : saic::Progress{};
      if (slot < 2)
        runs_[s].central[slot] =
            std::make_unique<CentralizedRun>(task.RunCentralized(seed, progress));
      else
        runs_[s].full[slot - 2] =
            std::make_unique<DecentralizedRun>(task.RunFullInformation(seed, progress));
    };
    if (one)
      run(0);
    else
      ParallelFor(tasks.size(), threads, "phase 1", quiet, run);
  }

  // The runs of `plan`'s phases at seed index s (null where the plan has no such phase): what
  // its codebooks are made from and OutcomeOf takes.
  const CentralizedRun* Centralized(const Plan& plan, int s) const {
    const PlannedPhase* phase = PhaseOf(plan, PhaseKind::kCentralized);
    return phase ? runs_[static_cast<std::size_t>(s)].central[Pair(*phase)].get() : nullptr;
  }
  const DecentralizedRun* FullInformation(const Plan& plan, int s) const {
    const PlannedPhase* phase = PhaseOf(plan, PhaseKind::kFullInformation);
    return phase ? runs_[static_cast<std::size_t>(s)].full[Pair(*phase)].get() : nullptr;
  }
  // The run's own centralized phase at seed index s, if it ran.
  const CentralizedRun* OwnCentralized(int s) const {
    return runs_[static_cast<std::size_t>(s)].central[0].get();
  }

 private:
  static constexpr int kSlots = 4;  // centralized own / pair, full information own / pair
  bool Pair(const PlannedPhase& phase) const {
    return phase.agents == kNumAgents && ex_.shortcut();
  }
  static int Slot(PhaseKind kind, bool pair) {
    return (kind == PhaseKind::kCentralized ? 0 : 2) + (pair ? 1 : 0);
  }
  static const PlannedPhase* PhaseOf(const Plan& plan, PhaseKind kind) {
    for (const PlannedPhase& phase : plan.phases)
      if (phase.kind == kind) return &phase;
    return nullptr;
  }
  struct Runs {
    std::array<std::unique_ptr<CentralizedRun>, 2> central;
    std::array<std::unique_ptr<DecentralizedRun>, 2> full;
  };
  const Experiment& ex_;
  std::uint64_t first_seed_;
  std::array<bool, kSlots> need_{};
  std::vector<Runs> runs_;
};

// The plan's phases in this process, writing what `saic-lab train` writes as each is there.
class LabExecutor : public PlanExecutor {
 public:
  LabExecutor(const Experiment& ex, std::uint64_t seed, std::string out)
      : ex_(ex), seed_(seed), out_(std::move(out)) {}

  void Codebooks(const PlannedPhase& phase, std::span<const Codebook> codebooks,
                 std::span<const std::vector<double>> values) override {
    if (!phase.result) return;
    const std::string scheme = SchemeName(phase.scheme);
    for (int i = 0; i < static_cast<int>(codebooks.size()); ++i) {
      Write("codebook_agent" + std::to_string(i + 1),
            CodebookToProto(codebooks[i], ex_.env(), scheme, i + 1, values[i]));
      std::printf("agent %d codebook (%s, B=%d, %d codes used):\n%s", i + 1, scheme.c_str(),
                  codebooks[i].bits, codebooks[i].NumUsed(),
                  CodebookMap(ex_.env(), codebooks[i]).c_str());
    }
  }
  CentralizedRun RunCentralized(const PlannedPhase& phase) override {
    // (ESAIC's shortcut: the 2-agent task's phase, its J against its own J*)
    const Experiment& ex = phase.agents == kNumAgents ? ex_.codebook_task() : ex_;
    CentralizedRun run = ex.RunCentralized(seed_, Progress(phase));
    spdlog::info("{}: J = {:.6f} ({:.4f} of J*)", phase.name, run.objective,
                 run.objective / ex.optimum());
    const Rendezvous& env = ex.env();
    std::vector<unsigned> agents;
    for (int i = 1; i <= env.agents(); ++i) agents.push_back(static_cast<unsigned>(i));
    Write("qtable_centralized",
          QTableProto("centralized", agents, env.num_joint_states(), env.num_joint_actions(),
                      "joint", 0, run.q, run.visits, env));
    return run;
  }
  DecentralizedRun RunFullInformation(const PlannedPhase& phase) override {
    const Experiment& ex = phase.agents == kNumAgents ? ex_.codebook_task() : ex_;
    DecentralizedRun run = ex.RunFullInformation(seed_, Progress(phase));
    spdlog::info("{}: J = {:.6f} ({:.4f} of J*)", phase.name, run.objective,
                 run.objective / ex.optimum());
    if (phase.result) WriteTables(phase, run);
    return run;
  }
  DecentralizedRun RunDecentralized(const PlannedPhase& phase,
                                    std::span<const Codebook> codebooks) override {
    DecentralizedRun run = ex_.RunDecentralized(phase, codebooks, seed_, Progress(phase));
    if (phase.result) WriteTables(phase, run);
    return run;
  }
  void RunGreedyExecution(const PlannedPhase&) override {
    SAIC_CHECK(false && "saic-lab train plans no greedy execution");
  }

  void Write(const std::string& base, const google::protobuf::Message& m) {
    const bool view = WriteMessage((fs::path(out_) / base).string(), m);
    files_.push_back(base + ".pb");
    if (view) files_.push_back(base + ".json");
  }
  const std::vector<std::string>& files() const { return files_; }

 private:
  saic::Progress Progress(const PlannedPhase& phase) const {
    return EpisodeProgress(
        phase.kind == PhaseKind::kFullInformation ? "full information" : SchemeName(phase.scheme),
        ex_.params().episodes);
  }
  void WriteTables(const PlannedPhase& phase, const DecentralizedRun& run) {
    const int n = ex_.env().num_cells();
    for (int i = 0; i < ex_.env().agents(); ++i)
      Write("qtable_agent" + std::to_string(i + 1),
            QTableProto(SchemeName(phase.scheme), {static_cast<unsigned>(i + 1)},
                        n * run.received_codes[i], kNumActions, "own_code", run.received_codes[i],
                        run.q[i], run.visits[i], ex_.env()));
  }

  const Experiment& ex_;
  std::uint64_t seed_;
  std::string out_;
  std::vector<std::string> files_;
};

}  // namespace

int Train(const Common& common, const TrainOptions& opt) {
  ExperimentParams params = common.params;
  std::vector<int> widths = !opt.widths.empty()             ? opt.widths
                            : !common.params.widths.empty() ? common.params.widths
                                                            : std::vector<int>{common.params.bits};
  const int agents = params.environment.agents;
  if (widths.size() != 1 && static_cast<int>(widths.size()) != agents)
    throw InputError("--bits: " + std::to_string(widths.size()) +
                     " widths: give one for every sender or one per agent (" +
                     std::to_string(agents) + ")");
  const int bits = *std::max_element(widths.begin(), widths.end());
  if (bits < 1) throw InputError("--bits: every sender silent: that is the scheme nocomm");
  const bool uneven = Uneven(widths);
  params.bits = bits;
  params.budget = bits;  // in the lab B = C (with widths per sender: C = their largest)
  params.widths = uneven ? widths : std::vector<int>{};
  const Experiment ex(params);
  const Rendezvous& env = ex.env();
  MakeDir(opt.out);
  const auto start = Clock::now();
  const std::string scheme = SchemeName(opt.scheme);
  std::string width_names;
  for (int b : widths) {
    if (!width_names.empty()) width_names += ',';
    width_names += std::to_string(b);
  }
  spdlog::info("train {} B={} seed {} K={} lanes {} on {}x{} goal {} ({})", scheme, width_names,
               opt.seed, params.episodes, params.lanes, env.grid(), env.grid(), env.goal() + 1,
               common.config_name);
  const Plan plan =
      uneven ? MakePlan(opt.scheme, params, widths) : MakePlan(opt.scheme, params, bits);
  LabExecutor executor(ex, opt.seed, opt.out);
  const PlanRuns runs = Execute(plan, ex, executor);
  pb::Result result = ResultOf(plan, ex, OutcomeOf(plan, runs), opt.seed, common.config_name);
  for (const std::string& f : executor.files()) result.add_files(f);
  result.set_seconds(std::chrono::duration<double>(Clock::now() - start).count());
  WriteMessage((fs::path(opt.out) / "result").string(), result);
  std::printf("scheme %s bits %s seed %llu: objective %.9f normalized %.6f (J* %.9f)\n",
              scheme.c_str(), InfoOf(opt.scheme).uses_bits ? width_names.c_str() : "0",
              static_cast<unsigned long long>(opt.seed), result.objective(), result.normalized(),
              ex.optimum());
  spdlog::info("wrote {}/result.json in {:.1f} s", opt.out, result.seconds());
  return 0;
}

int Sweep(const Common& common, const SweepOptions& opt) {
  MakeDir(opt.out);
  const auto start = Clock::now();
  ExperimentParams base = common.params;
  // B = C in the lab; the experiment needs a valid pair before any bit width is chosen.
  base.bits = opt.bits.front();
  base.budget = opt.bits.front();
  const Experiment probe(base);
  const double optimum = probe.optimum();
  auto has = [&](Scheme s) {
    return std::find(opt.schemes.begin(), opt.schemes.end(), s) != opt.schemes.end();
  };
  const int seeds = opt.seeds;
  spdlog::info("sweep: schemes {}, bits {}..{}, {} seeds, K = {}, lanes {}, {} threads ({})",
               opt.schemes.size(), opt.bits.front(), opt.bits.back(), seeds, base.episodes,
               base.lanes, opt.threads, common.config_name);
  // One row per learned policy: a plan per (scheme, width), whose phase 1 every plan of the
  // seed shares (the same phase, the same streams), so it runs once per seed.
  std::vector<Row> rows;
  for (int s = 0; s < seeds; ++s)
    for (Scheme k : opt.schemes) {
      if (UsesBits(k))
        for (int b : opt.bits) rows.push_back({k, b, static_cast<std::uint64_t>(s + 1), 0, 0});
      else
        rows.push_back({k, 0, static_cast<std::uint64_t>(s + 1), 0, 0});
    }
  // Phase 1, once per seed: what the rows' plans have, and the run's own centralized phase (it
  // normalizes the training measure) unless ESAIC's shortcut makes the codebooks elsewhere.
  Phase1Runs phase1(probe, seeds);
  for (const Row& r : rows) phase1.Need(MakePlan(r.scheme, base, std::max(r.bits, 1)));
  if (!probe.shortcut()) phase1.NeedOwnCentralized();
  phase1.Run(opt.threads, opt.quiet);
  // Phase 2: one task per row, its plan's result phase (phase 1's run where that is it).
  ParallelFor(rows.size(), opt.threads, "phase 2", opt.quiet, [&](std::size_t i) {
    Row& r = rows[i];
    const int s = static_cast<int>(r.seed) - 1;
    const Plan plan = MakePlan(r.scheme, base, std::max(r.bits, 1));
    const PlannedPhase& result = plan.Result();
    const CentralizedRun* central = phase1.Centralized(plan, s);
    const DecentralizedRun* full = phase1.FullInformation(plan, s);
    std::unique_ptr<DecentralizedRun> run;
    if (result.kind == PhaseKind::kDecentralized)
      run = std::make_unique<DecentralizedRun>(probe.RunDecentralized(
          result, probe.Codebooks(r.scheme, std::max(r.bits, 1), central, full), r.seed));
    const Outcome o = OutcomeOf(plan, central, full, run.get());
    r.objective = o.objective;
    r.training = o.training_return.value_or(0.0);
  });
  // The paper's training measure by the centralized phase's: the run's own (none with ESAIC's
  // shortcut and no centralized row: the 2-agent task's return measures another task).
  auto central_training = [&](int s) {
    const CentralizedRun* c = phase1.OwnCentralized(s);
    return c ? std::optional<double>(TrainingReturn(c->record)) : std::nullopt;
  };
  // Files, in a fixed order with fixed formats.
  std::ostringstream sweep, training;
  sweep << "scheme,bits,seed,episodes,objective,normalized\n";
  training << "scheme,bits,seed,episodes,training_return,by_optimum,by_centralized\n";
  for (const Row& r : rows) {
    const auto by_central = central_training(static_cast<int>(r.seed) - 1);
    sweep << SchemeName(r.scheme) << "," << r.bits << "," << r.seed << "," << base.episodes << ","
          << Fmt("%.9f", r.objective) << "," << Fmt("%.6f", r.objective / optimum) << "\n";
    training << SchemeName(r.scheme) << "," << r.bits << "," << r.seed << "," << base.episodes
             << "," << Fmt("%.9f", r.training) << "," << Fmt("%.6f", r.training / optimum) << ","
             << (by_central ? Fmt("%.6f", r.training / *by_central) : std::string()) << "\n";
  }
  WriteFileAtomically((fs::path(opt.out) / "sweep.csv").string(), sweep.str());
  WriteFileAtomically((fs::path(opt.out) / "training.csv").string(), training.str());

  // Summary table and the figure's data.
  std::map<std::pair<int, int>, std::vector<double>> by;  // (scheme, bits) -> normalized
  std::map<std::pair<int, int>, std::vector<double>> by_training;
  for (const Row& r : rows) {
    by[{static_cast<int>(r.scheme), r.bits}].push_back(r.objective / optimum);
    if (const auto c = central_training(static_cast<int>(r.seed) - 1))
      by_training[{static_cast<int>(r.scheme), r.bits}].push_back(r.training / *c);
  }
  std::ostringstream table;
  table << "J* = " << Fmt("%.9f", optimum) << " (" << probe.env().grid() << "x"
        << probe.env().grid() << ", goal " << probe.env().goal() + 1 << "), K = " << base.episodes
        << ", " << seeds << " seeds, config " << common.config_name << "\n";
  if (probe.shortcut())
    table << probe.env().agents()
          << " agents, codebooks made in the 2-agent task (ESAIC's shortcut)\n";
  table
      << "exact J / J* of the greedy policies       | paper's measure (training, by centralized)\n";
  table << "scheme       bits  mean      sd        min       max      | mean      sd\n";
  for (const auto& [key, v] : by) {
    const Stats st = StatsOf(v), tr = StatsOf(by_training[key]);
    char line[200];
    std::snprintf(line, sizeof line, "%-12s %4s  %.6f  %.6f  %.6f  %.6f | ",
                  SchemeName(static_cast<Scheme>(key.first)).c_str(),
                  key.second ? std::to_string(key.second).c_str() : "-", st.mean, st.sd, st.min,
                  st.max);
    table << line << (tr.n > 0 ? Fmt("%.6f", tr.mean) + "  " + Fmt("%.6f", tr.sd) : "-") << "\n";
  }
  WriteFileAtomically((fs::path(opt.out) / "summary.txt").string(), table.str());
  std::fputs(table.str().c_str(), stdout);

  std::ostringstream dat;
  std::string plots;
  int index = 0;
  const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b"};
  for (Scheme k : opt.schemes) {
    if (!UsesBits(k)) continue;
    dat << "# " << SchemeName(k) << "\n";
    for (int b : opt.bits) {
      const Stats st = StatsOf(by[{static_cast<int>(k), b}]);
      dat << b << " " << Fmt("%.6f", st.mean) << " " << Fmt("%.6f", st.min) << " "
          << Fmt("%.6f", st.max) << " " << Fmt("%.6f", st.sd) << "\n";
    }
    dat << "\n\n";
    const std::string c = colors[index % 5];
    plots += (plots.empty() ? "" : ", ") + std::string("dat index ") + std::to_string(index) +
             " using 1:2:3:4 with yerrorlines lw 2 pt 7 lc rgb '" + c + "' title '" +
             SchemeName(k) + " (mean, min-max)'";
    ++index;
  }
  std::string hlines;
  // The schemes whose policy does not depend on B are lines, coloured in the table's order.
  const char* line_colors[] = {"#ff7f0e", "#e6b800", "#7f7f7f", "#17becf"};
  int line = 0;
  for (Scheme k : kAllSchemes) {
    if (UsesBits(k)) continue;
    const std::string color = line_colors[line++ % 4];
    if (!has(k)) continue;
    const Stats st = StatsOf(by[{static_cast<int>(k), 0}]);
    hlines += ", " + Fmt("%.6f", st.mean) + " with lines dt 2 lw 2 lc rgb '" + color + "' title '" +
              SchemeName(k) + " (mean)'";
  }
  const std::string dat_path = (fs::path(opt.out) / "fig5.dat").string();
  WriteFileAtomically(dat_path, dat.str());
  std::ostringstream gp;
  gp << "dat = " << GpQuote(dat_path) << "\n"
     << "set title 'Normalized objective J/J* vs rate (" << probe.env().grid() << "x"
     << probe.env().grid() << ", goal " << probe.env().goal() + 1 << ", K = " << base.episodes
     << ", " << seeds << " seeds, exact evaluation)'\n"
     << "set xlabel 'C = B (bits per step)'\nset ylabel 'J / J*'\n"
     << "set xrange [" << opt.bits.front() - 0.3 << ":" << opt.bits.back() + 0.3 << "]\n"
     << "set yrange [0:1.08]\nset xtics 1\nset grid\nset key bottom right\n"
     << "plot 1 with lines lw 2 lc rgb 'black' title 'optimum J*'" << hlines
     << (plots.empty() ? "" : ", " + plots) << "\n";
  RunGnuplot((fs::path(opt.out) / "fig5.png").string(), gp.str());
  spdlog::info("wrote {}/sweep.csv, training.csv, summary.txt, fig5.png in {:.1f} s", opt.out,
               std::chrono::duration<double>(Clock::now() - start).count());
  return 0;
}

int Curves(const Common& common, const CurvesOptions& opt) {
  MakeDir(opt.out);
  ExperimentParams p = common.params;
  p.bits = p.budget = opt.bits;
  const Experiment ex(p);
  const std::int64_t k = p.episodes;
  const std::int64_t window = std::min<std::int64_t>(opt.window, k);
  // All schemes at C = bits, one seed; the centralized phase's curve is the run's own (with ESAIC's
  // shortcut the codebooks come from the 2-agent task's, a curve of another task: not drawn).
  const std::vector<Scheme> phase2 = {Scheme::kSaic, Scheme::kCic, Scheme::kPac, Scheme::kNoComm};
  Phase1Runs phase1(ex, 1, opt.seed);
  for (Scheme s : phase2) phase1.Need(MakePlan(s, p, opt.bits));
  if (!ex.shortcut()) phase1.NeedOwnCentralized();
  phase1.Run(opt.threads, false);
  std::vector<std::unique_ptr<DecentralizedRun>> runs(phase2.size());
  ParallelFor(phase2.size(), opt.threads, "phase 2", false, [&](std::size_t i) {
    const Plan plan = MakePlan(phase2[i], p, opt.bits);
    const auto cb = ex.Codebooks(phase2[i], opt.bits, phase1.Centralized(plan, 0),
                                 phase1.FullInformation(plan, 0));
    runs[i] = std::make_unique<DecentralizedRun>(ex.RunDecentralized(plan.Result(), cb, opt.seed));
  });
  const CentralizedRun* central = phase1.OwnCentralized(0);
  std::vector<std::pair<std::string, const std::vector<float>*>> series;
  if (central) series.push_back({"centralized", &central->record.returns});
  for (std::size_t i = 0; i < phase2.size(); ++i)
    series.push_back({SchemeName(phase2[i]), &runs[i]->record.returns});
  // Moving averages over `window` episodes, sampled every window/20 episodes.
  std::ostringstream csv;
  csv << "episode";
  for (auto& s : series) csv << "," << s.first;
  csv << "\n";
  const std::int64_t step = std::max<std::int64_t>(1, window / 20);
  std::vector<double> acc(series.size(), 0.0);
  for (std::int64_t e = 0; e < k; ++e) {
    for (std::size_t i = 0; i < series.size(); ++i) {
      acc[i] += (*series[i].second)[static_cast<std::size_t>(e)];
      if (e >= window) acc[i] -= (*series[i].second)[static_cast<std::size_t>(e - window)];
    }
    if (e + 1 >= window && (e + 1) % step == 0) {
      csv << e + 1;
      for (std::size_t i = 0; i < series.size(); ++i)
        csv << "," << Fmt("%.6f", acc[i] / static_cast<double>(window));
      csv << "\n";
    }
  }
  const std::string csv_path = (fs::path(opt.out) / "curves.csv").string();
  WriteFileAtomically(csv_path, csv.str());
  std::ostringstream gp;
  gp << "set datafile separator ','\nset key autotitle columnhead top left\n"
     << "set title 'Training return, moving average over " << window
     << " episodes (C = " << opt.bits << " bits, seed " << opt.seed << ")'\n"
     << "set xlabel 'episode'\nset ylabel 'discounted return'\nset grid\n"
     << "plot " << Fmt("%.6f", ex.optimum()) << " with lines lw 2 lc rgb 'black' title 'J*'";
  for (std::size_t i = 0; i < series.size(); ++i)
    gp << ", " << GpQuote(csv_path) << " using 1:" << i + 2 << " with lines lw 2";
  gp << "\n";
  RunGnuplot((fs::path(opt.out) / "fig3.png").string(), gp.str());
  std::printf("exact J / J* of the final greedy policies (C = %d, seed %llu):\n", opt.bits,
              static_cast<unsigned long long>(opt.seed));
  if (central) std::printf("  %-12s %.6f\n", "centralized", central->objective / ex.optimum());
  for (std::size_t i = 0; i < phase2.size(); ++i)
    std::printf("  %-12s %.6f\n", SchemeName(phase2[i]).c_str(), runs[i]->objective / ex.optimum());
  spdlog::info("wrote {} and fig3.png", csv_path);
  return 0;
}

int Map(const Common& common, const MapOptions& opt) {
  MakeDir(opt.out);
  ExperimentParams p = common.params;
  p.bits = p.budget = opt.bits;
  const Experiment ex(p);
  const Rendezvous& env = ex.env();
  // The phase the scheme's codebooks are made from (with ESAIC's shortcut in the 2-agent task).
  const Plan plan = MakePlan(opt.scheme, p, opt.bits);
  Phase1Runs phase1(ex, 1, opt.seed);
  phase1.Need(plan);
  phase1.Run(1, false);
  const auto cb = ex.Codebooks(opt.scheme, opt.bits, phase1.Centralized(plan, 0),
                               phase1.FullInformation(plan, 0));
  std::ostringstream dat;
  for (int i = 0; i < env.agents(); ++i) {
    std::printf("agent %d codebook (%s, B = %d, %d codes used, G = goal):\n%s", i + 1,
                SchemeName(opt.scheme).c_str(), opt.bits, cb[i].NumUsed(),
                CodebookMap(env, cb[i]).c_str());
    for (int y = 0; y < env.grid(); ++y) {
      for (int x = 0; x < env.grid(); ++x) {
        const int c = x + env.grid() * y;
        dat << x + 1 << " " << y + 1 << " " << (c == env.goal() ? -1 : cb[i].code[c]) << "\n";
      }
      dat << "\n";
    }
    dat << "\n";
  }
  const std::string dat_path = (fs::path(opt.out) / "fig4.dat").string();
  WriteFileAtomically(dat_path, dat.str());
  const int n = env.grid();
  std::ostringstream gp;
  gp << "set multiplot layout 1," << env.agents() << " title '" << SchemeName(opt.scheme)
     << " codebooks, B = " << opt.bits << " (" << n << "x" << n << ", goal " << env.goal() + 1
     << ", seed " << opt.seed << "; black = goal)'\n"
     << "set size ratio -1\nset xrange [0.5:" << n + 0.5 << "]\nset yrange [0.5:" << n + 0.5
     << "]\nset xtics 1\nset ytics 1\nset cbrange [-1:" << (1 << opt.bits) - 1 << "]\n"
     << "set palette defined (-1 'black', 0 '#440154', " << std::max(1, (1 << opt.bits) - 1)
     << " '#fde725')\nset cbtics 1\n";
  for (int i = 0; i < env.agents(); ++i)
    gp << "set title 'agent " << i + 1 << "'\nplot " << GpQuote(dat_path) << " index " << i
       << " using 1:2:3 with image notitle, '' index " << i
       << " using 1:2:($3 >= 0 ? sprintf('%d', $3) : 'G') with labels tc rgb 'white' notitle\n";
  gp << "unset multiplot\n";
  RunGnuplot((fs::path(opt.out) / "fig4.png").string(), gp.str());
  for (int i = 0; i < env.agents(); ++i)
    WriteMessage((fs::path(opt.out) / ("codebook_agent" + std::to_string(i + 1))).string(),
                 CodebookToProto(cb[i], env, SchemeName(opt.scheme), i + 1));
  spdlog::info("wrote {}/fig4.png", opt.out);
  return 0;
}

int Ceilings(const Common& common, const CeilingsOptions& opt) {
  MakeDir(opt.out);
  ExperimentParams base = common.params;
  base.bits = base.budget = opt.bits.front();
  const Experiment probe(base);
  const double optimum = probe.optimum();
  const Rendezvous& env = probe.env();
  // The bound needs Q* of the run's own task: value iteration, where it fits (K = 3 on 8 x 8:
  // 265 MB; K = 4 does not, and then only the planner's lower limit is given).
  ValueIterationResult own;
  const ValueIterationResult* exact = &probe.exact();
  if (exact->v.empty()) {
    exact = nullptr;
    if (ValueIterationBytes(env) <= kValueIterationMaxBytes) {
      own = ValueIteration(env);
      exact = &own;
    } else {
      spdlog::info("ceilings: no bound for {} agents on {} x {}: value iteration would need {} MB",
                   env.agents(), env.grid(), env.grid(), ValueIterationBytes(env) >> 20);
    }
  }
  const int max_evaluations = opt.max_evaluations >= 0     ? opt.max_evaluations
                              : env.agents() == kNumAgents ? 0
                              : env.agents() == 3
                                  ? 3000  // about 7 ms each on 8 x 8: one sweep of 1-bit tables
                                  : 60;   // about 1 s each at K = 4 on 8 x 8
  // Phase 1 where a plan has it (with ESAIC's shortcut in the 2-agent task).
  Phase1Runs phase1(probe, 1, opt.seed);
  for (Scheme k : opt.schemes)
    if (UsesBits(k))
      for (int b : opt.bits) phase1.Need(MakePlan(k, base, b));
  phase1.Run(opt.threads, false);
  struct Item {
    Scheme scheme;
    int bits;
    double learned = 0, planner = 0, bound = std::numeric_limits<double>::quiet_NaN();
    int evaluations = 0;
    double seconds = 0;
  };
  std::vector<Item> items;
  for (Scheme k : opt.schemes)
    if (UsesBits(k))
      for (int b : opt.bits) items.push_back({k, b});
  ParallelFor(items.size(), opt.threads, "learn + plan", false, [&](std::size_t i) {
    Item& it = items[i];
    const Experiment& ex = probe;
    const Plan scheme_plan = MakePlan(it.scheme, base, it.bits);
    const auto cb = ex.Codebooks(it.scheme, it.bits, phase1.Centralized(scheme_plan, 0),
                                 phase1.FullInformation(scheme_plan, 0));
    const DecentralizedRun run = ex.RunDecentralized(scheme_plan.Result(), cb, opt.seed);
    it.learned = run.objective;
    if (exact != nullptr) it.bound = InformationBound(ex.env(), *exact, cb).bound;
    PlannerOptions po;
    po.restarts = opt.restarts;
    po.seed = opt.seed;
    po.max_evaluations = max_evaluations;
    const auto start = Clock::now();
    const PlannerResult plan = PlanDecentralized(ex.env(), cb, {run.policy}, po);
    it.planner = plan.objective;
    it.evaluations = plan.evaluations;
    it.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  });
  std::ostringstream csv, table;
  csv << "scheme,bits,seed,learned,planner,bound\n";
  table << "codebook ceilings, normalized by J* = " << Fmt("%.9f", optimum) << " (seed " << opt.seed
        << ", K = " << base.episodes << ", " << env.agents() << " agents, " << common.config_name
        << ")\n"
        << "scheme  bits  learned   planner   bound     planner's evaluations, s\n";
  const auto bound = [&](const Item& it) {
    return std::isnan(it.bound) ? std::string("-") : Fmt("%.6f", it.bound / optimum);
  };
  for (const Item& it : items) {
    csv << SchemeName(it.scheme) << "," << it.bits << "," << opt.seed << ","
        << Fmt("%.6f", it.learned / optimum) << "," << Fmt("%.6f", it.planner / optimum) << ","
        << (std::isnan(it.bound) ? std::string() : Fmt("%.6f", it.bound / optimum)) << "\n";
    char line[200];
    std::snprintf(line, sizeof line, "%-6s  %4d  %.6f  %.6f  %-8s  %d, %.1f\n",
                  SchemeName(it.scheme).c_str(), it.bits, it.learned / optimum,
                  it.planner / optimum, bound(it).c_str(), it.evaluations, it.seconds);
    table << line;
  }
  if (max_evaluations > 0)
    table << "(the planner stops sweeping after " << max_evaluations
          << " exact evaluations: a lower limit; --max-evaluations)\n";
  WriteFileAtomically((fs::path(opt.out) / "ceilings.csv").string(), csv.str());
  std::fputs(table.str().c_str(), stdout);
  return 0;
}

int Widths(const Common& common, const WidthsOptions& opt) {
  RequireTwoAgents(common.params.environment, "saic-lab widths");
  MakeDir(opt.out);
  const auto start = Clock::now();
  ExperimentParams base = common.params;
  base.bits = base.budget = opt.max_bits;  // B = C: the largest width passes whole
  base.widths.clear();
  const Experiment probe(base);
  const double optimum = probe.optimum();
  const int seeds = opt.seeds, top = opt.max_bits;
  spdlog::info("widths: schemes {}, B_i in 0..{}, {} seeds, K = {}, lanes {}, {} threads ({})",
               opt.schemes.size(), top, seeds, base.episodes, base.lanes, opt.threads,
               common.config_name);
  // One row per (scheme, B_1, B_2, seed); (0, 0) is nocomm's, once per seed.
  struct Row {
    Scheme scheme;
    std::array<int, 2> widths;
    std::uint64_t seed;
    double learned = 0, bound = 0, planner = -1;  // planner: seed 1 only
  };
  std::vector<Row> rows;
  for (int s = 1; s <= seeds; ++s) {
    rows.push_back({Scheme::kNoComm, {0, 0}, static_cast<std::uint64_t>(s)});
    for (Scheme k : opt.schemes)
      for (int b0 = 0; b0 <= top; ++b0)
        for (int b1 = 0; b1 <= top; ++b1)
          if (b0 + b1 > 0) rows.push_back({k, {b0, b1}, static_cast<std::uint64_t>(s)});
  }
  Phase1Runs phase1(probe, seeds);
  for (Scheme k : opt.schemes) phase1.Need(MakePlan(k, base, 1));
  phase1.Run(opt.threads, opt.quiet);
  // Phase 2: each row's decentralized phase, the one `saic-lab train --bits B_1,B_2` runs.
  ParallelFor(rows.size(), opt.threads, "phase 2", opt.quiet, [&](std::size_t i) {
    Row& r = rows[i];
    const std::size_t s = r.seed - 1;
    const Plan plan = MakePlan(r.scheme, base.q_source, r.widths);
    const PlannedPhase& phase = plan.Result();
    const auto cb =
        probe.Codebooks(r.scheme, WidthsOf(phase, 2), phase1.Centralized(plan, static_cast<int>(s)),
                        phase1.FullInformation(plan, static_cast<int>(s)));
    const DecentralizedRun run = probe.RunDecentralized(phase, cb, r.seed);
    r.learned = run.objective;
    r.bound = InformationBound(probe.env(), probe.exact(), cb).bound;
    if (r.seed == 1) {
      PlannerOptions po;
      po.restarts = opt.restarts;
      po.seed = r.seed;
      r.planner = PlanDecentralized(probe.env(), cb, {run.policy}, po).objective;
    }
  });
  std::ostringstream csv;
  csv << "scheme,b1,b2,seed,episodes,objective,normalized,bound,planner\n";
  // scheme -> (b1, b2) -> normalized J per seed
  std::map<std::string, std::map<std::pair<int, int>, std::vector<double>>> by;
  std::map<std::string, std::map<std::pair<int, int>, std::pair<double, double>>> ceiling;
  for (const Row& r : rows) {
    const std::string name = SchemeName(r.scheme);
    csv << name << "," << r.widths[0] << "," << r.widths[1] << "," << r.seed << "," << base.episodes
        << "," << Fmt("%.9f", r.learned) << "," << Fmt("%.6f", r.learned / optimum) << ","
        << Fmt("%.6f", r.bound / optimum) << ","
        << (r.planner >= 0 ? Fmt("%.6f", r.planner / optimum) : std::string()) << "\n";
    const std::pair<int, int> key{r.widths[0], r.widths[1]};
    by[name][key].push_back(r.learned / optimum);
    if (r.seed == 1) ceiling[name][key] = {r.planner / optimum, r.bound / optimum};
  }
  WriteFileAtomically((fs::path(opt.out) / "widths.csv").string(), csv.str());
  // The table: per scheme, mean +- sd over the seeds, then seed 1's planner and bound.
  auto stats = [](const std::vector<double>& v) {
    double m = 0, q = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) q += (x - m) * (x - m);
    const double sd = v.size() > 1 ? std::sqrt(q / static_cast<double>(v.size() - 1)) : 0.0;
    return std::pair<double, double>{m, sd};
  };
  std::ostringstream table, data;
  table << "J/J* by widths per sender (B_1, B_2), J* = " << Fmt("%.9f", optimum) << ", " << seeds
        << " seeds, K = " << base.episodes << " (" << common.config_name << ")\n"
        << "scheme  B_1 B_2  mean      sd        planner   bound     (seed 1's codebooks)\n";
  std::vector<std::string> names;
  for (Scheme k : opt.schemes) names.push_back(SchemeName(k));
  const auto [nm, nsd] = stats(by["nocomm"][{0, 0}]);
  const auto [np, nb] = ceiling["nocomm"][{0, 0}];
  char line[200];
  std::snprintf(line, sizeof line, "%-6s  %3d %3d  %.6f  %.6f  %.6f  %.6f\n", "nocomm", 0, 0, nm,
                nsd, np, nb);
  table << line;
  int panel = 0;
  for (const std::string& name : names) {
    for (int b0 = 0; b0 <= top; ++b0)
      for (int b1 = 0; b1 <= top; ++b1) {
        const bool silent = b0 + b1 == 0;
        const auto [m, sd] = stats(silent ? by["nocomm"][{0, 0}] : by[name][{b0, b1}]);
        const auto [pl, bd] = silent ? ceiling["nocomm"][{0, 0}] : ceiling[name][{b0, b1}];
        if (!silent) {
          std::snprintf(line, sizeof line, "%-6s  %3d %3d  %.6f  %.6f  %.6f  %.6f\n", name.c_str(),
                        b0, b1, m, sd, pl, bd);
          table << line;
        }
        data << panel << " " << b0 << " " << b1 << " " << Fmt("%.4f", m) << "\n";
      }
    data << "\n\n";
    ++panel;
  }
  WriteFileAtomically((fs::path(opt.out) / "widths.txt").string(), table.str());
  WriteFileAtomically((fs::path(opt.out) / "widths.dat").string(), data.str());
  std::fputs(table.str().c_str(), stdout);
  // widths.png: one heat map per scheme, B_1 across, B_2 up, the mean J/J* written in each cell.
  std::ostringstream gp;
  const std::string dat = GpQuote((fs::path(opt.out) / "widths.dat").string());
  gp << "set multiplot layout 1," << names.size() << " title 'J/J* by widths per sender (mean of "
     << seeds << " seeds, " << common.config_name << ")'\n"
     << "set cbrange [0:1]\nset palette defined (0 '#f7fbff', 0.5 '#6baed6', 1 '#08306b')\n"
     << "set xrange [-0.5:" << top << ".5]\nset yrange [-0.5:" << top << ".5]\n"
     << "set xtics 1\nset ytics 1\nset xlabel 'B_1 (agent 1 sends)'\nset ylabel 'B_2'\n"
     << "set size square\nunset colorbox\n";
  for (std::size_t p = 0; p < names.size(); ++p)
    gp << "set title '" << names[p] << "'\nplot " << dat << " index " << p
       << " using 2:3:4 with image notitle, '' index " << p
       << " using 2:3:(sprintf('%.3f', $4)) with labels font ',13' "
          "textcolor rgb '#d62728' notitle\n";
  gp << "unset multiplot\n";
  RunGnuplot((fs::path(opt.out) / "widths.png").string(), gp.str(),
             std::to_string(380 * names.size() + 80) + ",460");
  spdlog::info("wrote {}/widths.csv, widths.txt and widths.png in {:.1f} s", opt.out,
               std::chrono::duration<double>(Clock::now() - start).count());
  return 0;
}

int Impairments(const Common& common, const ImpairmentsOptions& opt) {
  MakeDir(opt.out);
  const auto start = Clock::now();
  ExperimentParams base = common.params;
  base.bits = base.budget = opt.bits;  // B = C in the lab
  const Experiment ex(base);
  const Rendezvous& env = ex.env();
  const double optimum = ex.optimum();
  for (Scheme k : opt.schemes)
    if (k == Scheme::kCentralized)
      throw InputError("--schemes: centralized has no channel (use the others: " + SchemeNames() +
                       ")");
  // The grid: the erasure axis (e, 0) and the flip axis (0, f); (0, 0) once.
  std::vector<std::pair<double, double>> points;
  for (double e : opt.erasure) points.push_back({e, 0.0});
  for (double f : opt.flip)
    if (f > 0.0 || std::find(opt.erasure.begin(), opt.erasure.end(), 0.0) == opt.erasure.end())
      points.push_back({0.0, f});
  const int seeds = opt.seeds;
  const std::size_t np = points.size();
  spdlog::info(
      "impairments: {} schemes, B = C = {}, {} seeds, {} channel settings{}, K = {}, "
      "lanes {}, {} threads ({})",
      opt.schemes.size(), opt.bits, seeds, np,
      opt.train_impaired ? ", phase 2 also trained over each" : "", base.episodes, base.lanes,
      opt.threads, common.config_name);

  // Phase 1, once per seed, where a plan has it: the centralized phase (saic, pac with a learned
  // Q), the full-information phase (cic, full_information); with ESAIC's shortcut the codebooks'
  // in the 2-agent task.
  Phase1Runs phase1(ex, seeds);
  for (Scheme k : opt.schemes) phase1.Need(MakePlan(k, base, opt.bits));
  phase1.Run(opt.threads, opt.quiet);

  // Codebooks once per (scheme, seed); the plan's result phase and its channel's budget.
  struct Policy {
    Scheme scheme;
    int seed_index;
    PlannedPhase phase;
    int budget;
    const CentralizedRun* central;  // the plan's phase-1 runs (null where it has none)
    const DecentralizedRun* full;
    std::vector<Codebook> codebooks;
  };
  std::vector<Policy> policies;
  for (Scheme k : opt.schemes)
    for (int s = 0; s < seeds; ++s) {
      const Plan plan = MakePlan(k, base, opt.bits);
      const PlannedPhase& phase = plan.Result();
      policies.push_back({k,
                          s,
                          phase,
                          phase.channel.budget,
                          phase1.Centralized(plan, s),
                          phase1.FullInformation(plan, s),
                          {}});
    }
  ParallelFor(policies.size(), opt.threads, "codebooks", opt.quiet, [&](std::size_t i) {
    Policy& p = policies[i];
    p.codebooks = ex.Codebooks(p.scheme, opt.bits, p.central, p.full);
  });
  auto channel = [&](const Policy& p, std::size_t k) {
    ChannelParams c;
    c.budget = p.budget;
    c.erasure = points[k].first;
    c.flip = points[k].second;
    return c;
  };
  auto ideal = [&](std::size_t k) { return points[k].first == 0.0 && points[k].second == 0.0; };

  // Phase 2: one task per policy learned over the perfect channel (then evaluated exactly at
  // every point), and with --train-impaired one per (policy, impaired point), evaluated there.
  // Each task writes only its own slots: the result does not depend on the thread count.
  std::vector<double> clean(policies.size() * np, 0.0), impaired(policies.size() * np, 0.0);
  // Which bit's errors hurt: the clean-trained policy with one carried bit flipped (probability
  // f of the flip axis, f > 0), the others intact; one_bit[policy][f index * w + bit].
  std::vector<double> flips;
  for (double f : opt.flip)
    if (f > 0.0) flips.push_back(f);
  auto carried_bits = [&](const Policy& p) {
    int widest = 0;
    for (const Codebook& cb : p.codebooks) widest = std::max(widest, cb.bits);
    return std::min(widest, p.budget);
  };
  std::vector<std::vector<double>> one_bit(policies.size());
  struct Task {
    std::size_t policy;
    std::size_t point;  // np: the clean-trained task
  };
  std::vector<Task> tasks;
  for (std::size_t i = 0; i < policies.size(); ++i) tasks.push_back({i, np});
  if (opt.train_impaired)
    for (std::size_t i = 0; i < policies.size(); ++i)
      for (std::size_t k = 0; k < np; ++k)
        if (!ideal(k)) tasks.push_back({i, k});
  ParallelFor(tasks.size(), opt.threads, "phase 2", opt.quiet, [&](std::size_t t) {
    const Policy& p = policies[tasks[t].policy];
    const auto seed = static_cast<std::uint64_t>(p.seed_index + 1);
    const std::size_t k = tasks[t].point;
    if (k == np) {
      DecentralizedRun learned;
      const DecentralizedRun* run = p.full;  // full_information: phase 1 is the policy
      if (p.phase.kind == PhaseKind::kDecentralized) {
        learned = ex.RunDecentralized(p.phase, p.codebooks, seed);
        run = &learned;
      }
      for (std::size_t j = 0; j < np; ++j) {
        const double v = ExactObjective(env, run->policy, channel(p, j));
        // Over the perfect channel it is the exact evaluator's value (tested; checked here too).
        if (ideal(j)) SAIC_CHECK_LE(std::abs(v - run->objective), 1e-12);
        clean[tasks[t].policy * np + j] = v;
        // Over the perfect channel the impaired-trained run is this run (the same streams).
        if (ideal(j)) impaired[tasks[t].policy * np + j] = v;
      }
      const int w = carried_bits(p);
      std::vector<double>& out = one_bit[tasks[t].policy];
      for (double f : flips)
        for (int b = 0; b < w; ++b) {
          std::vector<double> per_bit(static_cast<std::size_t>(w), 0.0);
          per_bit[static_cast<std::size_t>(b)] = f;
          ChannelParams c;
          c.budget = p.budget;
          out.push_back(ExactObjective(env, run->policy, c, &per_bit));
        }
    } else {
      impaired[tasks[t].policy * np + k] =
          ex.RunDecentralized(p.phase, p.codebooks, seed, channel(p, k)).objective;
    }
  });

  // impairments.csv, in a fixed order with fixed formats.
  std::ostringstream csv;
  csv << "scheme,bits,seed,erasure,flip,trained_impaired,objective,normalized\n";
  for (int trained = 0; trained <= (opt.train_impaired ? 1 : 0); ++trained)
    for (std::size_t i = 0; i < policies.size(); ++i)
      for (std::size_t k = 0; k < np; ++k) {
        const Policy& p = policies[i];
        const double v = (trained ? impaired : clean)[i * np + k];
        csv << SchemeName(p.scheme) << "," << (UsesBits(p.scheme) ? opt.bits : 0) << ","
            << p.seed_index + 1 << "," << Fmt("%g", points[k].first) << ","
            << Fmt("%g", points[k].second) << "," << trained << "," << Fmt("%.9f", v) << ","
            << Fmt("%.6f", v / optimum) << "\n";
      }
  WriteFileAtomically((fs::path(opt.out) / "impairments.csv").string(), csv.str());

  // Mean and sd over seeds of J / J*, per scheme, point and training channel.
  auto stats = [&](Scheme k, std::size_t point, bool trained) {
    std::vector<double> v;
    for (std::size_t i = 0; i < policies.size(); ++i)
      if (policies[i].scheme == k)
        v.push_back((trained ? impaired : clean)[i * np + point] / optimum);
    return StatsOf(v);
  };
  std::ostringstream table;
  table << "J* = " << Fmt("%.9f", optimum) << " (" << env.grid() << "x" << env.grid() << ", goal "
        << env.goal() + 1 << "), B = C = " << opt.bits << ", K = " << base.episodes << ", " << seeds
        << " seeds, config " << common.config_name << "\n"
        << "exact J / J* over the impaired channel, mean +- sd over seeds; clean-trained: phase 2\n"
        << "learned over the perfect channel; impaired-trained: learned over the same channel\n"
        << "scheme       erasure  flip   clean-trained         "
        << (opt.train_impaired ? "impaired-trained" : "") << "\n";
  for (Scheme k : opt.schemes)
    for (std::size_t j = 0; j < np; ++j) {
      const Stats c = stats(k, j, false);
      char line[200];
      std::snprintf(line, sizeof line, "%-12s %-7s  %-5s  %.4f +- %.4f", SchemeName(k).c_str(),
                    Fmt("%g", points[j].first).c_str(), Fmt("%g", points[j].second).c_str(), c.mean,
                    c.sd);
      table << line;
      if (opt.train_impaired) {
        const Stats t = stats(k, j, true);
        std::snprintf(line, sizeof line, "      %.4f +- %.4f", t.mean, t.sd);
        table << line;
      }
      table << "\n";
    }
  // One bit at a time (bit 0 = the least significant carried bit).
  std::ostringstream bit_csv;
  bit_csv << "scheme,bits,seed,flip,bit,objective,normalized\n";
  for (std::size_t i = 0; i < policies.size(); ++i) {
    const Policy& p = policies[i];
    const int w = carried_bits(p);
    for (std::size_t fi = 0; fi < flips.size(); ++fi)
      for (int b = 0; b < w; ++b) {
        const double v = one_bit[i][fi * static_cast<std::size_t>(w) + static_cast<std::size_t>(b)];
        bit_csv << SchemeName(p.scheme) << "," << (UsesBits(p.scheme) ? opt.bits : 0) << ","
                << p.seed_index + 1 << "," << Fmt("%g", flips[fi]) << "," << b << ","
                << Fmt("%.9f", v) << "," << Fmt("%.6f", v / optimum) << "\n";
      }
  }
  WriteFileAtomically((fs::path(opt.out) / "bitflips.csv").string(), bit_csv.str());
  if (!flips.empty()) {
    table << "\nclean-trained, only one carried bit flipped (probability f; bit 0 = least "
             "significant), mean +- sd\nscheme       flip ";
    int widest = 0;
    for (const Policy& p : policies) widest = std::max(widest, carried_bits(p));
    for (int b = 0; b < widest; ++b) table << "  bit " << b << "           ";
    table << "\n";
    for (Scheme k : opt.schemes)
      for (std::size_t fi = 0; fi < flips.size(); ++fi) {
        int w = 0;
        for (const Policy& p : policies)
          if (p.scheme == k) w = carried_bits(p);
        if (w == 0) continue;  // nocomm carries nothing
        char line[80];
        std::snprintf(line, sizeof line, "%-12s %-5s", SchemeName(k).c_str(),
                      Fmt("%g", flips[fi]).c_str());
        table << line;
        for (int b = 0; b < w; ++b) {
          std::vector<double> v;
          for (std::size_t i = 0; i < policies.size(); ++i)
            if (policies[i].scheme == k)
              v.push_back(
                  one_bit[i][fi * static_cast<std::size_t>(w) + static_cast<std::size_t>(b)] /
                  optimum);
          const Stats st = StatsOf(v);
          std::snprintf(line, sizeof line, "  %.4f +- %.4f", st.mean, st.sd);
          table << line;
        }
        table << "\n";
      }
  }
  WriteFileAtomically((fs::path(opt.out) / "summary.txt").string(), table.str());
  std::fputs(table.str().c_str(), stdout);

  // The figure: J/J* vs erasure (f = 0) and vs flip (e = 0), a line per scheme, error bars sd.
  std::ostringstream dat;
  std::array<std::string, 2> plots;  // per panel
  int index = 0;
  const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#7f7f7f"};
  for (std::size_t ki = 0; ki < opt.schemes.size(); ++ki) {
    const Scheme k = opt.schemes[ki];
    for (int trained = 0; trained <= (opt.train_impaired ? 1 : 0); ++trained)
      for (int axis = 0; axis < 2; ++axis) {
        dat << "# " << SchemeName(k) << (trained ? " impaired-trained" : " clean-trained")
            << (axis == 0 ? " vs erasure" : " vs flip") << "\n";
        int rows = 0;
        for (std::size_t j = 0; j < np; ++j) {
          const bool on_axis = axis == 0 ? points[j].second == 0.0 : points[j].first == 0.0;
          if (!on_axis) continue;
          const Stats st = stats(k, j, trained != 0);
          dat << Fmt("%g", axis == 0 ? points[j].first : points[j].second) << " "
              << Fmt("%.6f", st.mean) << " " << Fmt("%.6f", st.sd) << "\n";
          ++rows;
        }
        dat << "\n\n";
        if (rows > 0)
          plots[axis] +=
              ", dat index " + std::to_string(index) + " using 1:2:3 with yerrorlines lw 2 dt " +
              (trained ? "2 pt 6" : "1 pt 7") + " lc rgb '" + colors[ki % 6] + "' title '" +
              SchemeName(k) + (trained ? " (impaired-trained)'" : " (clean-trained)'");
        ++index;
      }
  }
  const std::string dat_path = (fs::path(opt.out) / "impairments.dat").string();
  WriteFileAtomically(dat_path, dat.str());
  std::ostringstream gp;
  gp << "dat = " << GpQuote(dat_path) << "\n"
     << "set multiplot layout 1,2 title 'J/J* over an impaired channel (" << env.grid() << "x"
     << env.grid() << ", goal " << env.goal() + 1 << ", B = C = " << opt.bits
     << ", K = " << base.episodes << ", " << seeds << " seeds, mean +- sd; exact evaluation)'\n"
     << "set yrange [0:1.08]\nset grid\nset key top right at graph 0.98, graph 0.93 font ',9'\nset "
        "ylabel 'J / J*'\n"
     << "set samples 2\n";
  const char* xlabel[] = {"erasure probability e (f = 0)", "flip probability f per bit (e = 0)"};
  for (int axis = 0; axis < 2; ++axis) {
    const double hi = std::max(axis == 0 ? opt.erasure.back() : opt.flip.back(), 1e-3);
    gp << "set xrange [" << Fmt("%g", -0.03 * hi) << ":" << Fmt("%g", 1.03 * hi) << "]\n"
       << "set xlabel '" << xlabel[axis] << "'\nplot 1 with lines lw 1 lc rgb 'black' title "
       << "'optimum J*'" << plots[axis] << "\n";
  }
  gp << "unset multiplot\n";
  RunGnuplot((fs::path(opt.out) / "impairments.png").string(), gp.str(), "1400,620");
  spdlog::info("wrote {}/impairments.csv, bitflips.csv, summary.txt, impairments.png in {:.1f} s",
               opt.out, std::chrono::duration<double>(Clock::now() - start).count());
  return 0;
}

}  // namespace saic::lab
