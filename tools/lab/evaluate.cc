// saic-lab evaluate: the exact J of the greedy policy a run's files hold, rebuilt as every
// trainer builds it: the plan's result phase (plan.h) names the tables, and GreedyPolicyOf
// extracts each with that phase's streams and tie rule (from the config). The scheme, B and seed
// come from result.pb unless given. It writes nothing.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "lab.h"
#include "saic/check.h"
#include "saic/files.h"
#include "saic/joint.h"
#include "saic/runner.h"

namespace saic::lab {
namespace {

namespace fs = std::filesystem;

// The explicit file, else `name` in the run folder, else none.
std::string FileOf(const EvaluateOptions& opt, const std::string& given, const std::string& name) {
  if (!given.empty()) return given;
  if (opt.dir.empty()) return "";
  return (fs::path(opt.dir) / name).string();
}

std::string Need(const std::string& path, const std::string& what) {
  if (path.empty())
    throw InputError("evaluate: no " + what + " (give --codebooks DIR or the file)");
  return path;
}

// A codebook file of the run: the scheme, the agent and B it must have.
Codebook ReadCodebook(const std::string& path, const Rendezvous& env, const std::string& scheme,
                      int agent, int bits) {
  pb::Codebook m;
  ReadMessage(path, &m);
  const Codebook cb = CodebookFromProto(m, env, path);
  if (m.scheme() != scheme || m.agent() != static_cast<unsigned>(agent) || cb.bits != bits)
    throw InputError(path + ": the codebook of agent " + std::to_string(m.agent()) + ", scheme '" +
                     m.scheme() + "', B = " + std::to_string(cb.bits) + "; evaluating agent " +
                     std::to_string(agent) + " of " + scheme + " at B = " + std::to_string(bits));
  return cb;
}

// A Q-table file of the run, checked against the shape the run's codebooks give.
std::vector<double> ReadTable(const std::string& path, const Rendezvous& env,
                              const std::string& scheme, std::vector<unsigned> agents,
                              const QTableShape& shape) {
  pb::QTable m;
  ReadMessage(path, &m);
  QTableData t = QTableFromProto(m, env, shape, path);
  if (m.scheme() != scheme || std::vector<unsigned>(m.agents().begin(), m.agents().end()) != agents)
    throw InputError(path + ": a table of scheme '" + m.scheme() + "' for " +
                     std::to_string(m.agents_size()) + " agent(s) " +
                     (m.agents_size() > 0 ? std::to_string(m.agents(0)) : std::string("-")) +
                     "; evaluating " + scheme + " for agent " + std::to_string(agents.front()) +
                     (agents.size() > 1 ? " and " + std::to_string(agents.back()) : ""));
  return std::move(t.q);
}

}  // namespace

int Evaluate(const Common& common, const EvaluateOptions& opt) {
  const std::string result_path = FileOf(opt, opt.result, "result.pb");
  std::optional<pb::Result> result;
  if (!result_path.empty() && (!opt.result.empty() || fs::exists(result_path))) {
    pb::Result r;
    ReadMessage(result_path, &r);
    CheckResult(r, result_path);
    result = r;
  }
  const std::string scheme_name = !opt.scheme.empty() ? opt.scheme : result ? result->scheme() : "";
  if (scheme_name.empty())
    throw InputError("evaluate: no --scheme and no result.pb to take it from");
  const auto scheme = ParseScheme(scheme_name);
  if (!scheme) throw InputError("--scheme: unknown scheme '" + scheme_name + "'");
  int bits = opt.bits > 0 ? opt.bits : result ? static_cast<int>(result->bits()) : 0;
  if (!UsesBits(*scheme))
    bits = 0;
  else if (bits < 1)
    throw InputError("evaluate: --bits is needed for " + scheme_name);
  if (!opt.seed && !result)
    throw InputError("evaluate: no --seed and no result.pb to take it from");
  const std::uint64_t seed = opt.seed ? *opt.seed : result->seed();

  ExperimentParams params = common.params;
  params.bits = params.budget = std::max(bits, 1);  // in the lab B = C
  const int agents = params.environment.agents;
  // A width per sender where the run had them (result.pb's widths; B is then their largest)
  std::vector<int> widths;
  if (result && result->widths_size() > 0 && UsesBits(*scheme)) {
    if (result->widths_size() != agents)
      throw InputError(result_path + ": widths for " + std::to_string(result->widths_size()) +
                       " senders, the config's task has " + std::to_string(agents) + " agents");
    widths.assign(result->widths().begin(), result->widths().end());
    if (opt.bits > 0 && opt.bits != *std::max_element(widths.begin(), widths.end()))
      throw InputError("evaluate: --bits " + std::to_string(opt.bits) + ", but " + result_path +
                       " has a width per sender");
  }
  const Experiment ex(params);
  const Rendezvous& env = ex.env();
  const bool pair_files = !opt.codebook[0].empty() || !opt.qtable[0].empty() ||
                          !opt.codebook[1].empty() || !opt.qtable[1].empty();
  if (agents > kNumAgents && pair_files)
    throw InputError("evaluate: " + std::to_string(agents) +
                     " agents' files come from --codebooks DIR, not --codebook-1/--qtable-1");
  if (result && !(std::abs(result->optimum() - ex.optimum()) <= 1e-12 * ex.optimum()))
    throw InputError(result_path + ": J* " + std::to_string(result->optimum()) +
                     ", the config's task has J* " + std::to_string(ex.optimum()) +
                     ": the run had another grid, goal, rewards or gamma");
  const PlannedPhase phase = widths.empty() ? MakePlan(*scheme, params, std::max(bits, 1)).Result()
                                            : MakePlan(*scheme, params, widths).Result();
  // The file given for agent i (two agents may name theirs), else the one in the folder.
  const auto given = [](const std::array<std::string, 2>& files, int i) {
    return i < kNumAgents ? files[static_cast<std::size_t>(i)] : std::string();
  };
  double objective = 0.0;
  if (phase.kind == PhaseKind::kCentralized) {
    const std::string path =
        Need(FileOf(opt, opt.qtable_centralized, "qtable_centralized.pb"), "centralized Q-table");
    std::vector<unsigned> team;
    for (int i = 1; i <= agents; ++i) team.push_back(static_cast<unsigned>(i));
    const std::vector<double> q = ReadTable(path, env, "centralized", team, {"joint", 0});
    objective = ExactObjective(env, JointPolicy{GreedyPolicyOf(q, env.num_joint_actions(),
                                                               LearnerOf(ex.params(), phase.kind),
                                                               seed, phase.purpose, 0)});
  } else {
    const bool full = phase.kind == PhaseKind::kFullInformation;
    // (a scheme without B: the codebooks' own width, 0, as the trainer wrote them)
    const std::vector<int> sender_bits =
        UsesBits(*scheme) ? WidthsOf(phase, agents) : std::vector<int>(agents, bits);
    DecentralizedPolicy policy;
    policy.codebook.resize(static_cast<std::size_t>(agents));
    policy.action.resize(static_cast<std::size_t>(agents));
    for (int i = 0; i < agents; ++i) {
      const std::string id = std::to_string(i + 1);
      policy.codebook[i] =
          full ? FullInformationCodebook(env)
               : ReadCodebook(
                     Need(FileOf(opt, given(opt.codebook, i), "codebook_agent" + id + ".pb"),
                          "codebook of agent " + id),
                     env, scheme_name, i + 1, sender_bits[static_cast<std::size_t>(i)]);
    }
    for (int i = 0; i < agents; ++i) {
      const std::string id = std::to_string(i + 1);
      const int received = ReceivedFromAll(policy.codebook, i, phase.channel.budget);
      const std::string path = Need(FileOf(opt, given(opt.qtable, i), "qtable_agent" + id + ".pb"),
                                    "Q-table of agent " + id);
      const std::vector<double> q =
          ReadTable(path, env, scheme_name, {static_cast<unsigned>(i + 1)}, {"own_code", received});
      policy.action[i] = GreedyPolicyOf(q, kNumActions, LearnerOf(ex.params(), phase.kind), seed,
                                        phase.purpose, i);
    }
    objective = ExactObjective(env, policy);
  }
  std::printf("scheme %s bits %d seed %llu: objective %.9f normalized %.6f (J* %.9f)\n",
              scheme_name.c_str(), bits, static_cast<unsigned long long>(seed), objective,
              objective / ex.optimum(), ex.optimum());
  if (!result) return 0;
  if (result->scheme() != scheme_name || static_cast<int>(result->bits()) != bits ||
      result->seed() != seed) {
    std::printf("%s: of scheme %s bits %u seed %llu, not compared\n", result_path.c_str(),
                result->scheme().c_str(), result->bits(),
                static_cast<unsigned long long>(result->seed()));
    return 0;
  }
  // The same tables, streams and exact evaluation as the trainer's: the same double, bit for bit.
  if (objective == result->objective()) {
    std::printf("%s: objective %.9f, the same\n", result_path.c_str(), result->objective());
    return 0;
  }
  std::printf(
      "%s: objective %.17g, evaluated %.17g: they differ (another config's tie rule, or "
      "the files of different runs)\n",
      result_path.c_str(), result->objective(), objective);
  return 1;
}

}  // namespace saic::lab
