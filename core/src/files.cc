#include "saic/files.h"

#include <fcntl.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "saic/check.h"

namespace saic {
namespace {

namespace gp = google::protobuf;

class Collector : public gp::io::ErrorCollector {
 public:
  void AddError(int line, gp::io::ColumnNumber column, const std::string& message) override {
    if (first.empty()) first = Where(line, column) + message;
  }
  void AddWarning(int, gp::io::ColumnNumber, const std::string&) override {}
  static std::string Where(int line, gp::io::ColumnNumber column) {
    return std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": ";
  }
  std::string first;
};

// Finds where a field was written, for error messages: "file:line:col: field.path: ".
class Locator {
 public:
  Locator(std::string file, const gp::TextFormat::ParseInfoTree* tree)
      : file_(std::move(file)), tree_(tree) {}

  [[noreturn]] void Fail(const std::vector<std::string>& path, const std::string& what) const {
    std::ostringstream os;
    os << file_ << ":";
    bool exact = false;
    const auto loc = Find(path, &exact);
    if (loc.line >= 0) os << loc.line + 1 << ":" << loc.column + 1 << ":";
    os << " ";
    for (std::size_t i = 0; i < path.size(); ++i) os << (i ? "." : "") << path[i];
    if (!exact) os << " (not set: the default)";
    os << ": " << what;
    throw InputError(os.str());
  }

 private:
  // The location of the field, or of the innermost enclosing message that was written.
  gp::TextFormat::ParseLocation Find(const std::vector<std::string>& path, bool* exact) const {
    gp::TextFormat::ParseLocation none;
    *exact = false;
    if (!tree_) return none;
    const gp::Descriptor* d = pb::ExperimentConfig::descriptor();
    const gp::TextFormat::ParseInfoTree* t = tree_;
    gp::TextFormat::ParseLocation last;
    for (std::size_t i = 0; i < path.size(); ++i) {
      // "name[k]": the k-th of a repeated field (else its first)
      const std::size_t open = path[i].find('[');
      const gp::FieldDescriptor* f = d->FindFieldByName(path[i].substr(0, open));
      if (!f) return last;
      const int index = !f->is_repeated()           ? -1
                        : open == std::string::npos ? 0
                                                    : std::stoi(path[i].substr(open + 1));
      const auto here = t->GetLocation(f, index);
      if (here.line < 0) return last;  // not written: report the enclosing message, if any
      last = here;
      if (i + 1 == path.size()) *exact = true;
      if (i + 1 < path.size()) {
        if (f->type() != gp::FieldDescriptor::TYPE_MESSAGE) return last;
        t = t->GetTreeForNested(f, index);
        d = f->message_type();
        if (!t) return last;
      }
    }
    return last;
  }

  std::string file_;
  const gp::TextFormat::ParseInfoTree* tree_;
};

std::string Num(double v, int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

void CheckLearner(const Locator& at, const std::string& phase, const pb::LearnerConfig& c) {
  auto fail = [&](const char* field, const std::string& what) { at.Fail({phase, field}, what); };
  auto in01 = [](double v) { return v >= 0.0 && v <= 1.0; };
  if (!(c.alpha() > 0.0 && c.alpha() <= 1.0)) fail("alpha", Num(c.alpha()) + " is outside (0,1]");
  if (!std::isfinite(c.q_init())) fail("q_init", "must be finite");
  if (!(c.ucb_c() >= 0.0 && std::isfinite(c.ucb_c())))
    fail("ucb_c", Num(c.ucb_c()) + " must be >= 0");
  if (!(c.count_init() >= 0.0)) fail("count_init", Num(c.count_init()) + " must be >= 0");
  if (!in01(c.epsilon_start())) fail("epsilon_start", Num(c.epsilon_start()) + " is outside [0,1]");
  if (!in01(c.epsilon_end())) fail("epsilon_end", Num(c.epsilon_end()) + " is outside [0,1]");
  if (!in01(c.epsilon_decay_fraction()))
    fail("epsilon_decay_fraction", Num(c.epsilon_decay_fraction()) + " is outside [0,1]");
  if (!(c.epsilon_visits() >= 0.0 && std::isfinite(c.epsilon_visits())))
    fail("epsilon_visits", Num(c.epsilon_visits()) + " must be finite and >= 0");
  if (c.epsilon_visits() > 0.0 && c.exploration() != pb::EPSILON_GREEDY)
    fail("epsilon_visits", "applies to exploration EPSILON_GREEDY only");
  if (!in01(c.greedy_tail_fraction()))
    fail("greedy_tail_fraction", Num(c.greedy_tail_fraction()) + " is outside [0,1]");
  if (!in01(c.hysteretic_beta()))
    fail("hysteretic_beta", Num(c.hysteretic_beta()) + " is outside [0,1]");
  if (!(c.lenient_k() >= 0.0)) fail("lenient_k", Num(c.lenient_k()) + " must be >= 0");
  if (!(c.lenient_t_max() >= 0.0)) fail("lenient_t_max", Num(c.lenient_t_max()) + " must be >= 0");
  if (!in01(c.lenient_decay())) fail("lenient_decay", Num(c.lenient_decay()) + " is outside [0,1]");
  if (c.stuck_steps() < 0) fail("stuck_steps", std::to_string(c.stuck_steps()) + " must be >= 0");
}

ExperimentParams Convert(const pb::ExperimentConfig& c, const Locator& at) {
  if (c.format_version() != kConfigFormat)
    at.Fail({"format_version"}, "version " + std::to_string(c.format_version()) +
                                    " is not supported (this build reads version " +
                                    std::to_string(kConfigFormat) + ")");
  const auto& e = c.environment();
  if (e.grid() < 2 || e.grid() > 64)
    at.Fail({"environment", "grid"}, std::to_string(e.grid()) + " is outside 2..64");
  if (e.goal() < 1 || e.goal() > e.grid() * e.grid())
    at.Fail({"environment", "goal"}, std::to_string(e.goal()) + " is outside the " +
                                         std::to_string(e.grid()) + "x" + std::to_string(e.grid()) +
                                         " grid (cells 1.." + std::to_string(e.grid() * e.grid()) +
                                         ")");
  if (!(e.gamma() >= 0.0 && e.gamma() < 1.0))
    at.Fail({"environment", "gamma"}, Num(e.gamma()) + " is outside [0,1)");
  if (!std::isfinite(e.reward_one())) at.Fail({"environment", "reward_one"}, "must be finite");
  if (!std::isfinite(e.reward_both())) at.Fail({"environment", "reward_both"}, "must be finite");
  if (e.step_cap() < 0)
    at.Fail({"environment", "step_cap"}, std::to_string(e.step_cap()) + " must be >= 0");
  if (!(e.slip() >= 0.0 && e.slip() <= 1.0))
    at.Fail({"environment", "slip"}, Num(e.slip()) + " is outside [0,1]");
  if (e.agents() < 2 || e.agents() > kMaxAgents)
    at.Fail({"environment", "agents"},
            std::to_string(e.agents()) + " is outside 2.." + std::to_string(kMaxAgents));
  if (const double joint = JointStateCount(e.grid(), e.agents()); joint >= kJointStateLimit)
    at.Fail({"environment", "agents"}, std::to_string(e.agents()) + " agents on the " +
                                           std::to_string(e.grid()) + "x" +
                                           std::to_string(e.grid()) + " grid have " + Num(joint) +
                                           " joint states, more than 2^31 - 1");
  if (e.start_weights_size() > 0) {
    EnvironmentParams probe;
    probe.grid = e.grid();
    probe.goal = e.goal();
    probe.start_weights.assign(e.start_weights().begin(), e.start_weights().end());
    try {
      Validate(probe);
    } catch (const InputError& err) {
      at.Fail({"environment", "start_weights"}, err.what());
    }
  }
  const auto& t = c.training();
  if (t.episodes() < 1)
    at.Fail({"training", "episodes"}, "K = " + std::to_string(t.episodes()) + " must be >= 1");
  if (t.lanes() < 1 || t.lanes() > 4096)
    at.Fail({"training", "lanes"}, std::to_string(t.lanes()) + " is outside 1..4096");
  CheckLearner(at, "centralized", c.centralized());
  CheckLearner(at, "full_information", c.full_information());
  CheckLearner(at, "decentralized", c.decentralized());
  for (const auto& [name, l] :
       {std::pair<const char*, const pb::LearnerConfig*>{"centralized", &c.centralized()},
        {"full_information", &c.full_information()},
        {"decentralized", &c.decentralized()}})
    if (l->reward_shaping() != pb::NO_SHAPING && !(e.reward_one() > 0.0 && e.reward_both() > 0.0))
      at.Fail({name, "reward_shaping"},
              pb::RewardShapingKind_Name(l->reward_shaping()) +
                  " scales between the rewards R1 and R2: both must be > 0");
  if (c.centralized().reward_shaping() == pb::OWN_ARRIVALS)
    at.Fail({"centralized", "reward_shaping"},
            "OWN_ARRIVALS: one joint learner has no arrival of its own (ARRIVALS is the team's)");
  const auto& m = c.communication();
  const std::vector<int> widths =
      m.bits_size() > 0 ? std::vector<int>(m.bits().begin(), m.bits().end()) : std::vector<int>{2};
  const int agents = e.agents();
  if (widths.size() != 1 && static_cast<int>(widths.size()) != agents)
    at.Fail({"communication", "bits"}, std::to_string(widths.size()) + " widths: give one for " +
                                           "every sender or one per agent (" +
                                           std::to_string(agents) + ")");
  const int top = *std::max_element(widths.begin(), widths.end());
  for (int b : widths) {
    if (widths.size() == 1 ? b < 1 : b < 0)
      at.Fail({"communication", "bits"},
              "B = " + std::to_string(b) + " must be >= " + (widths.size() == 1 ? "1" : "0"));
    if (b > 16) at.Fail({"communication", "bits"}, "B = " + std::to_string(b) + " must be <= 16");
  }
  if (top < 1) at.Fail({"communication", "bits"}, "every sender silent: that is the scheme nocomm");
  if (m.budget() > 30)
    at.Fail({"communication", "budget"}, "C = " + std::to_string(m.budget()) + " must be <= 30");
  if (top > m.budget())
    at.Fail({"communication", m.bits_size() > 0 || !m.has_budget() ? "bits" : "budget"},
            "B = " + std::to_string(top) +
                " exceeds the channel budget C = " + std::to_string(m.budget()));
  for (int r : m.rates())
    if (r < 1 || r > 16)
      at.Fail({"communication", "rates"}, "rate " + std::to_string(r) + " is outside 1..16");
  for (int k = 0; k < m.combinations_size(); ++k) {
    const auto& w = m.combinations(k).bits();
    const std::vector<std::string> where = {"communication",
                                            "combinations[" + std::to_string(k) + "]", "bits"};
    if (w.size() != 1 && w.size() != agents)
      at.Fail(where, std::to_string(w.size()) + " widths: give one for every sender or one per " +
                         "agent (" + std::to_string(agents) + ")");
    for (int b : w)
      if (b < 0 || b > 16) at.Fail(where, "B = " + std::to_string(b) + " is outside 0..16");
    if (*std::max_element(w.begin(), w.end()) < 1) at.Fail(where, "every sender silent");
  }
  const auto& b = c.codebook();
  if (!(b.empirical_tail_fraction() > 0.0 && b.empirical_tail_fraction() <= 1.0))
    at.Fail({"codebook", "empirical_tail_fraction"},
            Num(b.empirical_tail_fraction()) + " is outside (0,1]");
  if (!(b.cic_tail_fraction() > 0.0 && b.cic_tail_fraction() <= 1.0))
    at.Fail({"codebook", "cic_tail_fraction"}, Num(b.cic_tail_fraction()) + " is outside (0,1]");
  if (!(b.pac_tolerance() >= 0.0 && b.pac_tolerance() < 1.0))
    at.Fail({"codebook", "pac_tolerance"}, Num(b.pac_tolerance()) + " is outside [0,1)");
  if (!(b.pac_gap_fraction() >= 0.0 && b.pac_gap_fraction() <= 1.0))
    at.Fail({"codebook", "pac_gap_fraction"}, Num(b.pac_gap_fraction()) + " is outside [0,1]");
  if (b.pac_weights() == pb::OCCUPANCY && b.q_source() == pb::EXACT)
    at.Fail({"codebook", "pac_weights"},
            "OCCUPANCY weighs by the learned centralized policy's occupancy: it needs q_source "
            "LEARNED or POLICY");
  if (b.from_agents() != 0 && b.from_agents() != kNumAgents)
    at.Fail({"codebook", "from_agents"},
            std::to_string(b.from_agents()) + ": 0 (the run's own task) or 2 (the 2-agent task)");

  ExperimentParams p;
  p.environment = {e.grid(),
                   e.goal(),
                   e.reward_one(),
                   e.reward_both(),
                   e.gamma(),
                   e.step_cap(),
                   {e.start_weights().begin(), e.start_weights().end()},
                   e.slip(),
                   e.agents()};
  p.episodes = t.episodes();
  p.lanes = t.lanes();
  p.centralized = ToLearnerParams(c.centralized());
  p.full_information = ToLearnerParams(c.full_information());
  p.decentralized = ToLearnerParams(c.decentralized());
  p.value_distribution = b.value_distribution() == pb::EMPIRICAL ? ValueDistribution::kEmpirical
                                                                 : ValueDistribution::kUniform;
  p.empirical_tail_fraction = b.empirical_tail_fraction();
  p.cic_tail_fraction = b.cic_tail_fraction();
  p.q_source = b.q_source() == pb::EXACT    ? QSource::kExact
               : b.q_source() == pb::POLICY ? QSource::kPolicy
                                            : QSource::kLearned;
  p.pac_tolerance = b.pac_tolerance();
  p.pac_gap_fraction = b.pac_gap_fraction();
  p.pac_weights = b.pac_weights() == pb::OCCUPANCY ? PacWeights::kOccupancy : PacWeights::kStart;
  p.codebook_from_agents = b.from_agents();
  p.bits = top;
  if (Uneven(widths)) p.widths = widths;  // (one value, or all alike: every sender at `bits`)
  p.budget = m.budget();
  if (m.rates_size() > 0) p.rates.assign(m.rates().begin(), m.rates().end());
  for (const auto& w : m.combinations())
    p.combinations.emplace_back(w.bits().begin(), w.bits().end());
  Validate(p);  // the core's own checks, as a backstop
  return p;
}

}  // namespace

LearnerParams ToLearnerParams(const pb::LearnerConfig& c) {
  LearnerParams p;
  p.alpha = c.alpha();
  p.q_init = c.q_init();
  p.exploration = c.exploration() == pb::EPSILON_GREEDY ? Exploration::kEpsilonGreedy
                  : c.exploration() == pb::GREEDY       ? Exploration::kGreedy
                                                        : Exploration::kUcb;
  p.ucb_c = c.ucb_c();
  p.count_init = c.count_init();
  p.ucb_log_t_plus_one = c.ucb_log_t_plus_one();
  p.epsilon_start = c.epsilon_start();
  p.epsilon_end = c.epsilon_end();
  p.epsilon_decay_fraction = c.epsilon_decay_fraction();
  p.epsilon_visits = c.epsilon_visits();
  p.greedy_tail_fraction = c.greedy_tail_fraction();
  p.update = c.update() == pb::HYSTERETIC ? UpdateRule::kHysteretic
             : c.update() == pb::LENIENT  ? UpdateRule::kLenient
                                          : UpdateRule::kQLearning;
  p.hysteretic_beta = c.hysteretic_beta();
  p.lenient_k = c.lenient_k();
  p.lenient_t_max = c.lenient_t_max();
  p.lenient_decay = c.lenient_decay();
  p.ties = c.ties() == pb::LOWEST_INDEX ? TieBreak::kLowestIndex : TieBreak::kRandom;
  p.stuck_steps = c.stuck_steps();
  p.shaping = c.reward_shaping() == pb::ARRIVALS       ? RewardShaping::kArrivals
              : c.reward_shaping() == pb::OWN_ARRIVALS ? RewardShaping::kOwnArrivals
                                                       : RewardShaping::kNone;
  return p;
}

pb::ExperimentConfig DefaultConfig() { return pb::ExperimentConfig(); }

ExperimentParams ParseConfig(const std::string& text, const std::string& name,
                             pb::ExperimentConfig* raw) {
  pb::ExperimentConfig cfg;
  gp::TextFormat::Parser parser;
  Collector collector;
  gp::TextFormat::ParseInfoTree tree;
  parser.RecordErrorsTo(&collector);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &cfg))
    throw InputError(name + ":" + (collector.first.empty() ? " cannot parse" : collector.first));
  const Locator at(name, &tree);
  ExperimentParams p;
  try {
    p = Convert(cfg, at);
  } catch (const InputError&) {
    throw;
  }
  if (raw) *raw = cfg;
  return p;
}

ExperimentParams LoadConfig(const std::string& path, pb::ExperimentConfig* raw) {
  return ParseConfig(ReadFile(path), path, raw);
}

pb::Codebook CodebookToProto(const Codebook& cb, const Rendezvous& env, const std::string& scheme,
                             int agent_id, const std::vector<double>& values) {
  pb::Codebook m;
  m.set_format_version(kCodebookFormat);
  m.set_scheme(scheme);
  m.set_agent(static_cast<unsigned>(agent_id));
  m.set_bits(static_cast<unsigned>(cb.bits));
  m.set_grid(static_cast<unsigned>(env.grid()));
  m.set_goal(static_cast<unsigned>(env.goal() + 1));
  for (int c : cb.code) m.add_code(static_cast<unsigned>(c));
  for (double v : values) m.add_value(v);
  return m;
}

Codebook CodebookFromProto(const pb::Codebook& m, const Rendezvous& env, const std::string& path) {
  auto fail = [&](const std::string& what) { throw InputError(path + ": " + what); };
  if (m.format_version() != kCodebookFormat)
    fail("codebook format version " + std::to_string(m.format_version()) +
         " is not supported (this build reads version " + std::to_string(kCodebookFormat) + ")");
  if (static_cast<int>(m.grid()) != env.grid() || static_cast<int>(m.goal()) != env.goal() + 1)
    fail("the codebook is for a " + std::to_string(m.grid()) + "x" + std::to_string(m.grid()) +
         " grid with goal " + std::to_string(m.goal()) + ", the run has " +
         std::to_string(env.grid()) + "x" + std::to_string(env.grid()) + " with goal " +
         std::to_string(env.goal() + 1));
  Codebook cb;
  cb.bits = static_cast<int>(m.bits());
  for (unsigned c : m.code()) cb.code.push_back(static_cast<int>(std::min(c, 1u << 20)));
  try {
    Validate(cb, env);
  } catch (const InputError& e) {
    fail(e.what());
  }
  return cb;
}

pb::QTable QTableProto(const std::string& scheme, std::vector<unsigned> agents, int states,
                       int actions, const std::string& layout, int received,
                       const std::vector<double>& q, const std::vector<double>& visits,
                       const Rendezvous& env) {
  pb::QTable t;
  t.set_format_version(kQTableFormat);
  t.set_scheme(scheme);
  for (unsigned a : agents) t.add_agents(a);
  t.set_num_states(static_cast<unsigned>(states));
  t.set_num_actions(static_cast<unsigned>(actions));
  t.set_state_layout(layout);
  t.set_received_codes(static_cast<unsigned>(received));
  for (double v : q) t.add_q(v);
  for (double v : visits) t.add_visits(v);
  t.set_grid(static_cast<unsigned>(env.grid()));
  t.set_goal(static_cast<unsigned>(env.goal() + 1));
  return t;
}

int QTableShape::num_states(const Rendezvous& env) const {
  return layout == "joint" ? env.num_joint_states() : env.num_cells() * received_codes;
}

int QTableShape::num_actions(const Rendezvous& env) const {
  return layout == "joint" ? env.num_joint_actions() : kNumActions;
}

QTableData QTableFromProto(const pb::QTable& m, const Rendezvous& env, const QTableShape& want,
                           const std::string& path) {
  auto fail = [&](const std::string& what) { throw InputError(path + ": " + what); };
  if (m.format_version() != kQTableFormat)
    fail("Q-table format version " + std::to_string(m.format_version()) +
         " is not supported (this build reads version " + std::to_string(kQTableFormat) + ")");
  if (m.state_layout() != "joint" && m.state_layout() != "own_code")
    fail("state_layout " + Shown(m.state_layout()) + " is neither joint nor own_code");
  if (m.state_layout() != want.layout)
    fail("a " + m.state_layout() + " table, the run needs a " + want.layout + " one");
  if (static_cast<int>(m.grid()) != env.grid() || static_cast<int>(m.goal()) != env.goal() + 1)
    fail("the table is for a " + std::to_string(m.grid()) + "x" + std::to_string(m.grid()) +
         " grid with goal " + std::to_string(m.goal()) + ", the run has " +
         std::to_string(env.grid()) + "x" + std::to_string(env.grid()) + " with goal " +
         std::to_string(env.goal() + 1));
  if (m.received_codes() != static_cast<unsigned>(want.received_codes))
    fail("received_codes " + std::to_string(m.received_codes()) + ", the run's codebooks give " +
         std::to_string(want.received_codes));
  const int states = want.num_states(env), actions = want.num_actions(env);
  if (m.num_states() != static_cast<unsigned>(states) ||
      m.num_actions() != static_cast<unsigned>(actions))
    fail(std::to_string(m.num_states()) + " states x " + std::to_string(m.num_actions()) +
         " actions, the run needs " + std::to_string(states) + " x " + std::to_string(actions));
  const auto size = static_cast<std::size_t>(states) * static_cast<std::size_t>(actions);
  if (static_cast<std::size_t>(m.q_size()) != size ||
      static_cast<std::size_t>(m.visits_size()) != size)
    fail(std::to_string(m.q_size()) + " q values and " + std::to_string(m.visits_size()) +
         " visit counts, " + std::to_string(states) + " x " + std::to_string(actions) + " needs " +
         std::to_string(size) + " of each");
  CheckTableValues(path, m.q(), m.visits());
  return {{m.q().begin(), m.q().end()}, {m.visits().begin(), m.visits().end()}};
}

void CheckResult(const pb::Result& r, const std::string& path) {
  auto fail = [&](const std::string& what) { throw InputError(path + ": " + what); };
  auto Num12 = [](double v) { return Num(v, 12); };
  if (r.format_version() != kResultFormat)
    fail("result format version " + std::to_string(r.format_version()) +
         " is not supported (this build reads version " + std::to_string(kResultFormat) + ")");
  const auto scheme = ParseScheme(r.scheme());
  if (!scheme) fail("unknown scheme " + Shown(r.scheme()));
  if (UsesBits(*scheme) ? r.bits() < 1 || r.bits() > kMaxCodeBits : r.bits() != 0)
    fail("bits " + std::to_string(r.bits()) + " for scheme " + r.scheme() +
         (UsesBits(*scheme) ? " (1.." + std::to_string(kMaxCodeBits) + ")"
                            : std::string(" (0: its policy does not depend on B)")));
  if (r.widths_size() > 0) {
    if (!UsesBits(*scheme) || r.widths_size() < 2 || r.widths_size() > kMaxAgents)
      fail(std::to_string(r.widths_size()) + " widths per sender for scheme " + r.scheme() +
           " (2.." + std::to_string(kMaxAgents) + ", for a scheme with B)");
    unsigned top = 0;
    for (unsigned b : r.widths()) top = std::max(top, b);
    if (top != r.bits())
      fail("the widths per sender reach " + std::to_string(top) + ", bits is " +
           std::to_string(r.bits()));
  }
  if (r.episodes() < 1) fail("episodes " + std::to_string(r.episodes()) + " must be >= 1");
  if (r.lanes() < 1 || r.lanes() > 4096)
    fail("lanes " + std::to_string(r.lanes()) + " is outside 1..4096");
  if (!(std::isfinite(r.optimum()) && r.optimum() > 0.0))
    fail("optimum " + Num12(r.optimum()) + " is not a finite J* > 0");
  if (!std::isfinite(r.objective())) fail("objective " + Num12(r.objective()) + " is not finite");
  // No policy beats the optimum (both are exact; 1e-9 of slack for the solver's rounding).
  if (r.objective() > r.optimum() * (1.0 + 1e-9))
    fail("objective " + Num12(r.objective()) + " exceeds the optimum " + Num12(r.optimum()));
  if (!(std::abs(r.normalized() - r.objective() / r.optimum()) <= 1e-12))
    fail("normalized " + Num12(r.normalized()) +
         " is not objective / optimum = " + Num12(r.objective() / r.optimum()));
  if (!std::isfinite(r.closed_form_optimum())) fail("closed_form_optimum is not finite");
  if (!std::isfinite(r.training_return()) || !std::isfinite(r.training_normalized()))
    fail("the training return is not finite");
  if (r.lane_steps() < 0) fail("lane_steps " + std::to_string(r.lane_steps()) + " must be >= 0");
  if (!(std::isfinite(r.seconds()) && r.seconds() >= 0.0))
    fail("seconds " + Num12(r.seconds()) + " must be >= 0");
}

pb::Result ResultOf(const Plan& plan, const Experiment& experiment, const Outcome& outcome,
                    std::uint64_t seed, const std::string& config_name) {
  const ExperimentParams& p = experiment.params();
  pb::Result r;
  r.set_format_version(kResultFormat);
  r.set_scheme(SchemeName(plan.scheme));
  r.set_bits(static_cast<unsigned>(plan.bits));
  for (int b : plan.widths) r.add_widths(static_cast<unsigned>(b));
  r.set_seed(seed);
  r.set_episodes(p.episodes);
  r.set_lanes(p.lanes);
  r.set_optimum(experiment.optimum());
  // (the closed form holds only for moves that never slip; 0 otherwise)
  if (experiment.env().slip() == 0.0)
    r.set_closed_form_optimum(experiment.env().ClosedFormOptimum());
  r.set_config_name(config_name);
  r.set_objective(outcome.objective);
  r.set_normalized(outcome.objective / experiment.optimum());
  if (outcome.training_return) {
    r.set_training_return(*outcome.training_return);
    r.set_training_normalized(*outcome.training_return / experiment.optimum());
  }
  r.set_lane_steps(outcome.lane_steps);
  return r;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read error");
  return ss.str();
}

namespace {

// SAIC_BENCH_NO_FSYNC=1: the bench's switch (see files.h), read once.
bool Flushes() {
  static const bool on = [] {
    const char* v = std::getenv("SAIC_BENCH_NO_FSYNC");
    return !(v && std::string(v) == "1");
  }();
  return on;
}

[[noreturn]] void Fail(const std::string& path, const std::string& what, int error) {
  throw InputError(path + ": " + what + ": " + std::strerror(error));
}

// The folder a rename into `path` changes ("." for a bare name).
std::string FolderOf(const std::string& path) {
  const std::string parent = std::filesystem::path(path).parent_path().string();
  return parent.empty() ? std::string(".") : parent;
}

void FlushFolder(const std::string& folder) {
  if (!Flushes()) return;
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) Fail(folder, "cannot open the folder to flush it", errno);
  if (::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    Fail(folder, "cannot flush the folder", error);
  }
  ::close(fd);
}

// Renames `tmp` onto `path` and flushes the folder; `tmp` goes on failure.
void RenameIntoPlace(const std::string& tmp, const std::string& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    Fail(path, "cannot rename " + tmp + " into place", error);
  }
  FlushFolder(FolderOf(path));
}

// "<name>.tmp.<digits>" after a leading dot: the pid of the writer, else 0.
long TemporaryPid(const std::string& name) {
  static const std::string kMark = ".tmp.";
  if (name.size() < 2 || name[0] != '.') return 0;
  const auto at = name.rfind(kMark);
  if (at == std::string::npos || at < 2 || at + kMark.size() == name.size()) return 0;
  long pid = 0;
  for (std::size_t i = at + kMark.size(); i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9' || pid > 100000000) return 0;
    pid = pid * 10 + (name[i] - '0');
  }
  return pid;
}

}  // namespace

bool DurableWrites() { return Flushes(); }

std::string TemporaryPath(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::string name(".");  // built up in place: GCC 12 warns (-Wrestrict) on "." + string
  name.append(target.filename().string()).append(".tmp.").append(std::to_string(::getpid()));
  return (target.parent_path() / name).string();
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = TemporaryPath(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) Fail(tmp, "cannot create", errno);
  auto fail = [&](const std::string& what, int error) {
    ::close(fd);
    ::unlink(tmp.c_str());
    Fail(tmp, what, error);
  };
  for (std::size_t done = 0; done < bytes.size();) {
    const ::ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail("write failed", errno);
    done += static_cast<std::size_t>(n);
  }
  if (Flushes() && ::fsync(fd) != 0) fail("cannot flush", errno);
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    Fail(tmp, "cannot close", error);
  }
  RenameIntoPlace(tmp, path);
}

void CommitFile(const std::string& tmp, const std::string& path) {
  if (Flushes()) {
    const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) Fail(tmp, "cannot open to flush it", errno);
    if (::fsync(fd) != 0) {
      const int error = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      Fail(tmp, "cannot flush", error);
    }
    ::close(fd);
  }
  RenameIntoPlace(tmp, path);
}

AppendFile::AppendFile(const std::string& path, std::uint64_t keep) : path_(path) {
  if (keep == 0) return;  // created at the first write-out
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) Fail(path, "cannot open", errno);
  auto fail = [&](const std::string& what, int error) {
    ::close(fd_);
    fd_ = -1;
    Fail(path, what, error);
  };
  struct stat st {};
  if (::fstat(fd_, &st) != 0) fail("cannot stat", errno);
  if (static_cast<std::uint64_t>(st.st_size) < keep) {
    ::close(fd_);
    fd_ = -1;
    throw InputError(path + ": " + std::to_string(st.st_size) + " bytes, the checkpoint wrote " +
                     std::to_string(keep) + " (another --out, or a file changed since?)");
  }
  if (::ftruncate(fd_, static_cast<off_t>(keep)) != 0) fail("cannot cut back", errno);
  size_ = keep;
}

AppendFile::AppendFile(AppendFile&& other) noexcept
    : path_(std::move(other.path_)),
      fd_(std::exchange(other.fd_, -1)),
      buffer_(std::move(other.buffer_)),
      size_(other.size_),
      folder_pending_(other.folder_pending_) {}

AppendFile& AppendFile::operator=(AppendFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = std::exchange(other.fd_, -1);
    buffer_ = std::move(other.buffer_);
    size_ = other.size_;
    folder_pending_ = other.folder_pending_;
  }
  return *this;
}

AppendFile::~AppendFile() {
  if (fd_ >= 0) ::close(fd_);
}

void AppendFile::Append(std::string_view bytes) {
  if (path_.empty()) return;
  buffer_.append(bytes);
  if (buffer_.size() >= (1u << 20)) WriteOut();
}

void AppendFile::WriteOut() {
  if (fd_ < 0) {  // new: created (or emptied) now
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0666);
    if (fd_ < 0) Fail(path_, "cannot create", errno);
    folder_pending_ = true;
  }
  for (std::size_t done = 0; done < buffer_.size();) {
    const ::ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) Fail(path_, "write failed", errno);
    done += static_cast<std::size_t>(n);
  }
  size_ += buffer_.size();
  buffer_.clear();
}

std::uint64_t AppendFile::Sync() {
  if (path_.empty()) return 0;
  WriteOut();
  if (Flushes() && ::fsync(fd_) != 0) Fail(path_, "cannot flush", errno);
  if (folder_pending_) {
    FlushFolder(FolderOf(path_));
    folder_pending_ = false;
  }
  return size_;
}

std::vector<std::string> RemoveStaleTemporaries(const std::string& folder) {
  namespace fs = std::filesystem;
  std::vector<std::string> removed;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const long pid = TemporaryPid(it->path().filename().string());
    if (pid <= 0 || !it->is_regular_file(ec)) continue;
    // A writer that still runs (another process sharing the folder) keeps its file.
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code gone;
    if (fs::remove(it->path(), gone)) removed.push_back(it->path().string());
  }
  if (ec) throw InputError(folder + ": cannot list the folder: " + ec.message());
  std::sort(removed.begin(), removed.end());
  return removed;
}

void WriteJson(const std::string& path, const google::protobuf::Message& msg) {
  std::string json;
  gp::util::JsonPrintOptions opt;
  opt.add_whitespace = true;
  opt.always_print_primitive_fields = true;
  opt.preserve_proto_field_names = true;
  const auto status = gp::util::MessageToJsonString(msg, &json, opt);
  SAIC_CHECK(status.ok());
  WriteFileAtomically(path, json);
}

bool WriteMessage(const std::string& base, const google::protobuf::Message& msg) {
  std::string bytes;
  SAIC_CHECK(msg.SerializeToString(&bytes));
  const bool view = bytes.size() <= kJsonViewMaxBytes;
  if (view)
    WriteJson(base + ".json", msg);  // the view first, the truth last (files.h)
  else
    std::filesystem::remove(base + ".json");  // no view of another message beside this one
  WriteFileAtomically(base + ".pb", bytes);
  return view;
}

void ReadMessage(const std::string& path, google::protobuf::Message* msg) {
  const std::string bytes = ReadFile(path);
  if (!msg->ParseFromString(bytes))
    throw InputError(path + ": not a valid " + msg->GetDescriptor()->full_name() +
                     " (truncated or of another type)");
}

}  // namespace saic
