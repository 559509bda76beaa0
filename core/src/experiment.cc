#include "saic/experiment.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include "saic/check.h"
#include "saic/joint.h"
#include "saic/plan.h"
#include "saic/quantizer.h"

namespace saic {

std::vector<int> CombinationWidths(const std::vector<int>& combination, int agents) {
  SAIC_CHECK(combination.size() == 1 || static_cast<int>(combination.size()) == agents);
  return combination.size() == 1
             ? std::vector<int>(static_cast<std::size_t>(agents), combination[0])
             : combination;
}

bool Uneven(std::span<const int> widths) {
  return std::adjacent_find(widths.begin(), widths.end(), std::not_equal_to<>()) != widths.end();
}

std::string WidthsText(std::span<const int> widths, char separator) {
  SAIC_CHECK(!widths.empty());
  std::string text = std::to_string(widths[0]);
  if (Uneven(widths))
    for (std::size_t j = 1; j < widths.size(); ++j)
      text.append(1, separator).append(std::to_string(widths[j]));
  return text;
}

void Validate(const ExperimentParams& p) {
  Validate(p.environment);
  std::ostringstream err;
  if (p.codebook_from_agents != 0 && p.codebook_from_agents != kNumAgents)
    err << "codebook from_agents " << p.codebook_from_agents
        << ": the codebooks come from the run's own task (0) or from the 2-agent task (2)";
  else if (p.episodes < 1)
    err << "episodes " << p.episodes << " must be >= 1";
  else if (p.lanes < 1 || p.lanes > 4096)
    err << "lanes " << p.lanes << " is outside 1..4096";
  else if (p.bits < 1)
    err << "bits " << p.bits << " must be >= 1";
  else if (p.bits > 16)
    err << "bits " << p.bits << " must be <= 16";
  else if (p.bits > p.budget)
    err << "bits " << p.bits << " exceed the channel budget " << p.budget;
  else if (!p.widths.empty() && static_cast<int>(p.widths.size()) != p.environment.agents)
    err << p.widths.size() << " widths for " << p.environment.agents << " agents";
  else if (!p.widths.empty() && (*std::min_element(p.widths.begin(), p.widths.end()) < 0 ||
                                 *std::max_element(p.widths.begin(), p.widths.end()) != p.bits))
    err << "the widths per sender are outside 0.." << p.bits << " or miss bits " << p.bits;
  else if (std::any_of(p.combinations.begin(), p.combinations.end(), [&](const auto& c) {
             return c.size() != 1 && static_cast<int>(c.size()) != p.environment.agents;
           }))
    err << "a combination of widths gives neither one width nor one per agent ("
        << p.environment.agents << ")";
  else if (std::any_of(p.combinations.begin(), p.combinations.end(), [](const auto& c) {
             return *std::min_element(c.begin(), c.end()) < 0 ||
                    *std::max_element(c.begin(), c.end()) < 1 ||
                    *std::max_element(c.begin(), c.end()) > 16;
           }))
    err << "a combination of widths has a width outside 0..16, or every sender silent";
  else if (!(p.empirical_tail_fraction > 0 && p.empirical_tail_fraction <= 1))
    err << "empirical_tail_fraction " << p.empirical_tail_fraction << " is outside (0,1]";
  else if (!(p.cic_tail_fraction > 0 && p.cic_tail_fraction <= 1))
    err << "cic_tail_fraction " << p.cic_tail_fraction << " is outside (0,1]";
  else if (!(p.pac_tolerance >= 0 && p.pac_tolerance < 1))
    err << "pac_tolerance " << p.pac_tolerance << " is outside [0,1)";
  else if (!(p.pac_gap_fraction >= 0 && p.pac_gap_fraction <= 1))
    err << "pac_gap_fraction " << p.pac_gap_fraction << " is outside [0,1]";
  else if (p.pac_weights == PacWeights::kOccupancy && p.q_source == QSource::kExact)
    err << "pac_weights OCCUPANCY weighs by the learned centralized policy's occupancy: it needs "
           "q_source LEARNED or POLICY";
  for (const LearnerParams* l : {&p.centralized, &p.full_information, &p.decentralized})
    if (err.str().empty() && l->shaping != RewardShaping::kNone &&
        !(p.environment.reward_one > 0.0 && p.environment.reward_both > 0.0))
      err << "reward_shaping ARRIVALS or OWN_ARRIVALS needs rewards R1 > 0 and R2 > 0 (it scales "
             "between them)";
  if (err.str().empty() && p.centralized.shaping == RewardShaping::kOwnArrivals)
    err << "centralized reward_shaping OWN_ARRIVALS: one joint learner has no arrival of its own";
  if (!err.str().empty()) throw InputError(err.str());
  for (const LearnerParams* l : {&p.centralized, &p.full_information, &p.decentralized})
    Validate(*l);
}

namespace {

LearnerParams WithGamma(LearnerParams l, double gamma) {
  l.gamma = gamma;
  return l;
}

std::vector<double> Normalized(const std::vector<double>& v) {
  const double s = std::accumulate(v.begin(), v.end(), 0.0);
  std::vector<double> out(v.size(), 0.0);
  if (s > 0)
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i] / s;
  return out;
}

}  // namespace

namespace {

// ESAIC's shortcut: the codebooks of a team of more than two made in the 2-agent task.
bool Shortcut(const ExperimentParams& p) {
  return p.codebook_from_agents == kNumAgents && p.environment.agents != kNumAgents;
}

// Value iteration where a result needs it: always for two agents (cheap, and the ceilings use
// it), for more only when the codebooks are made from Q* in the run's own task (a closed form
// gives J* otherwise).
bool NeedsValueIteration(const ExperimentParams& p) {
  return p.environment.agents == kNumAgents || p.environment.slip > 0.0 ||
         (p.q_source == QSource::kExact && !Shortcut(p));
}

// The shortcut's 2-agent task: the run's parameters with two agents and no shortcut.
std::shared_ptr<const Experiment> PairOf(const ExperimentParams& p) {
  if (!Shortcut(p)) return nullptr;
  ExperimentParams two = p;
  two.environment.agents = kNumAgents;
  two.codebook_from_agents = 0;
  two.widths.clear();
  return std::make_shared<const Experiment>(two);
}

}  // namespace

Experiment::Experiment(const ExperimentParams& params)
    : params_(params),
      env_((Validate(params), params.environment)),
      exact_(NeedsValueIteration(params_) ? ValueIteration(env_) : ValueIterationResult{}),
      optimum_(exact_.v.empty() ? env_.ClosedFormOptimum() : exact_.optimum),
      pair_(PairOf(params_)) {
  params_.centralized = WithGamma(params_.centralized, env_.gamma());
  params_.full_information = WithGamma(params_.full_information, env_.gamma());
  params_.decentralized = WithGamma(params_.decentralized, env_.gamma());
}

PhaseOptions Experiment::Options(std::uint64_t purpose, std::uint64_t seed, const Progress& p,
                                 double visit_tail) const {
  PhaseOptions o;
  o.episodes = params_.episodes;
  o.lanes = params_.lanes;
  o.seed = seed;
  o.purpose = purpose;
  o.visit_tail_fraction = visit_tail;
  o.progress = p;
  return o;
}

CentralizedRun Experiment::RunCentralized(std::uint64_t seed, const Progress& progress) const {
  const PlannedPhase phase = CentralizedPhase();
  const PhaseOptions opt =
      Options(phase.purpose, seed, progress, VisitTailOf(params_, PhaseKind::kCentralized));
  CentralizedTeam team(env_, LearnerOf(params_, PhaseKind::kCentralized), opt);
  CentralizedRun run;
  run.record = RunPhase(env_, team, opt);
  run.q = team.learner().q_values();
  run.visits = team.learner().visit_counts();
  run.policy.joint_action = GreedyPolicyOf(team.learner(), seed, opt.purpose, 0);
  run.objective = ExactObjective(env_, run.policy);
  return run;
}

DecentralizedRun Experiment::RunDecentralized(const PlannedPhase& phase,
                                              std::span<const Codebook> codebooks,
                                              std::uint64_t seed, const Progress& progress) const {
  return RunDecentralized(phase, codebooks, seed, phase.channel, progress);
}

DecentralizedRun Experiment::RunDecentralized(const PlannedPhase& phase,
                                              std::span<const Codebook> codebooks,
                                              std::uint64_t seed, const ChannelParams& channel,
                                              const Progress& progress) const {
  SAIC_CHECK(phase.kind == PhaseKind::kDecentralized || phase.kind == PhaseKind::kFullInformation);
  const PhaseOptions opt = Options(phase.purpose, seed, progress, VisitTailOf(params_, phase.kind));
  DecentralizedTeam team(env_, codebooks, LearnerOf(params_, phase.kind), opt, channel);
  const auto k = static_cast<std::size_t>(env_.agents());
  DecentralizedRun run;
  run.codebooks.assign(codebooks.begin(), codebooks.end());
  run.q.resize(k);
  run.visits.resize(k);
  run.received_codes.resize(k);
  run.policy.codebook.resize(k);
  run.policy.action.resize(k);
  run.record = RunPhase(env_, team, opt);
  for (int i = 0; i < env_.agents(); ++i) {
    run.q[i] = team.learner(i).q_values();
    run.visits[i] = team.learner(i).visit_counts();
    run.received_codes[i] = team.received_codes(i);
    run.policy.codebook[i] = codebooks[i];
    run.policy.action[i] = GreedyPolicyOf(team.learner(i), seed, opt.purpose, i);
  }
  bool ideal = channel.erasure == 0.0 && channel.flip == 0.0;
  for (const Codebook& cb : codebooks) ideal = ideal && cb.bits <= channel.budget;
  run.objective =
      ideal ? ExactObjective(env_, run.policy) : ExactObjective(env_, run.policy, channel);
  return run;
}

DecentralizedRun Experiment::RunFullInformation(std::uint64_t seed,
                                                const Progress& progress) const {
  const std::vector<Codebook> full(static_cast<std::size_t>(env_.agents()),
                                   FullInformationCodebook(env_));
  return RunDecentralized(FullInformationPhase(), full, seed, progress);
}

std::vector<double> Experiment::StartDistribution() const {
  std::vector<double> p(static_cast<std::size_t>(env_.num_cells()));
  for (int c = 0; c < env_.num_cells(); ++c) p[c] = env_.StartProbability(c);
  return p;
}

std::vector<double> Experiment::PartnerDistribution(const CentralizedRun* centralized,
                                                    int agent) const {
  return CellDistribution(centralized, agent == 0 ? 1 : 0);
}

std::vector<double> Experiment::CellDistribution(const CentralizedRun* centralized,
                                                 int agent) const {
  if (params_.value_distribution == ValueDistribution::kUniform || centralized == nullptr)
    return StartDistribution();
  return Normalized(centralized->record.visits[static_cast<std::size_t>(agent)]);
}

std::vector<double> Experiment::CellValues(const std::vector<double>& q, int agent,
                                           const std::vector<double>& partner_p) const {
  const int n = env_.num_cells(), actions = env_.num_joint_actions();
  SAIC_CHECK_EQ(q.size(), static_cast<std::size_t>(env_.num_joint_states()) *
                              static_cast<std::size_t>(actions));
  std::vector<double> v(static_cast<std::size_t>(n), 0.0);
  if (env_.agents() == kNumAgents) {
    for (int o = 0; o < n; ++o)
      for (int oj = 0; oj < n; ++oj) {
        if (partner_p[oj] <= 0.0) continue;
        const int s = agent == 0 ? env_.JointIndex(o, oj) : env_.JointIndex(oj, o);
        const double* row = &q[static_cast<std::size_t>(s) * kNumJointActions];
        v[o] += *std::max_element(row, row + kNumJointActions) * partner_p[oj];
      }
    return v;
  }
  // K agents: the sum over the others' cells (each drawn from partner_p) of max_a Q.
  std::array<int, kMaxAgents> cells{};
  for (int s = 0; s < env_.num_joint_states(); ++s) {
    env_.CellsOf(s, cells);
    double p = 1.0;
    for (int j = 0; j < env_.agents() && p > 0.0; ++j)
      if (j != agent) p *= partner_p[static_cast<std::size_t>(cells[j])];
    if (p <= 0.0) continue;
    const double* row = &q[static_cast<std::size_t>(s) * static_cast<std::size_t>(actions)];
    v[static_cast<std::size_t>(cells[agent])] += *std::max_element(row, row + actions) * p;
  }
  return v;
}

std::vector<std::vector<double>> Experiment::CodebookValues(
    Scheme scheme, const CentralizedRun* centralized) const {
  if (pair_) {  // each agent's: the 2-agent task's first agent's
    const auto two = pair_->CodebookValues(scheme, centralized);
    return std::vector<std::vector<double>>(static_cast<std::size_t>(env_.agents()), two[0]);
  }
  std::vector<std::vector<double>> values(static_cast<std::size_t>(env_.agents()));
  if (InfoOf(scheme).codebooks != CodebookSource::kCentralizedQ) return values;
  const std::vector<double> q = CodebookQ(centralized);
  for (int i = 0; i < env_.agents(); ++i)
    values[i] = CellValues(q, i, PartnerDistribution(centralized, i));
  return values;
}

std::vector<double> Experiment::CodebookQ(const CentralizedRun* centralized) const {
  if (params_.q_source == QSource::kExact) return exact_.q;
  SAIC_CHECK(centralized != nullptr);
  if (params_.q_source == QSource::kPolicy) return PolicyQ(env_, centralized->policy);
  return centralized->q;
}

std::vector<Codebook> Experiment::Codebooks(Scheme scheme, int bits,
                                            const CentralizedRun* centralized,
                                            const DecentralizedRun* full_information) const {
  const std::vector<int> widths(static_cast<std::size_t>(env_.agents()), bits);
  return Codebooks(scheme, widths, centralized, full_information);
}

std::vector<Codebook> Experiment::Codebooks(Scheme scheme, std::span<const int> widths,
                                            const CentralizedRun* centralized,
                                            const DecentralizedRun* full_information) const {
  SAIC_CHECK_EQ(static_cast<int>(widths.size()), env_.agents());
  std::vector<Codebook> cb(static_cast<std::size_t>(env_.agents()));
  if (pair_) {  // ESAIC's shortcut: each agent's is the 2-agent task's first agent's
    std::map<int, Codebook> by_width;  // made once per width
    for (int i = 0; i < env_.agents(); ++i) {
      const int w = widths[static_cast<std::size_t>(i)];
      auto it = by_width.find(w);
      if (it == by_width.end())
        it = by_width
                 .emplace(w, pair_->Codebooks(scheme, std::vector<int>{w, w}, centralized,
                                              full_information)[0])
                 .first;
      cb[i] = it->second;
    }
    return cb;
  }
  std::vector<double> q;  // the Q the codebooks are made from (SAIC, pac)
  if (InfoOf(scheme).codebooks == CodebookSource::kCentralizedQ) q = CodebookQ(centralized);
  std::vector<double> occupancy;  // pac's state weights (pac_weights OCCUPANCY), made once
  for (int i = 0; i < env_.agents(); ++i) {
    const int bits = widths[static_cast<std::size_t>(i)];
    if (bits == 0) {  // a silent sender
      cb[i] = NoCommunicationCodebook(env_);
      continue;
    }
    switch (scheme) {
      case Scheme::kSaic: {
        const std::vector<double> partner_p = PartnerDistribution(centralized, i);
        const std::vector<double> own_p = CellDistribution(centralized, i);
        cb[i] = KMedianCodebook(CellValues(q, i, partner_p), own_p, bits);
        break;
      }
      case Scheme::kCic:
        SAIC_CHECK(full_information != nullptr);
        cb[i] =
            LloydCodebook(env_.num_cells(), Normalized(full_information->record.visits[i]), bits);
        break;
      case Scheme::kPac: {
        const std::vector<double> partner_p = PartnerDistribution(centralized, i);
        const std::vector<double> own_p = CellDistribution(centralized, i);
        if (params_.pac_weights == PacWeights::kOccupancy && occupancy.empty())
          occupancy = Occupancy(env_, centralized->policy);
        cb[i] = PacCodebook(env_, q, i, own_p, partner_p, CellValues(q, i, partner_p), bits,
                            params_.pac_tolerance, params_.pac_gap_fraction,
                            occupancy.empty() ? nullptr : &occupancy);
        break;
      }
      case Scheme::kNoComm:
        cb[i] = NoCommunicationCodebook(env_);
        break;
      case Scheme::kCentralized:
      case Scheme::kFullInformation:
        cb[i] = FullInformationCodebook(env_);
        break;
    }
  }
  return cb;
}

Codebook KMedianCodebook(const std::vector<double>& cell_values, const std::vector<double>& p,
                         int bits) {
  const Partition part = KMedian(cell_values, p, 1 << bits);
  return Codebook{bits, part.group};
}

Codebook LloydCodebook(int num_cells, const std::vector<double>& p, int bits) {
  std::vector<double> index(static_cast<std::size_t>(num_cells));
  for (int c = 0; c < num_cells; ++c) index[c] = c + 1;  // the cell index 1..N*N
  const Partition part = LloydMax(index, p, 1 << bits);
  return Codebook{bits, part.group};
}

namespace {

// pac's value of a group from its summed contributions: sum over the partner's observations
// pj of w[pj] max_b sum[pj * actions + b]. The partner's actions are a template argument A
// where they are the five of one agent (two agents: the merge loop's inner loop unrolls), 0
// for `actions` at run time.
template <int A>
double GroupValue(const double* sum, const std::vector<double>& w, int actions) {
  const int width = A > 0 ? A : actions;
  double f = 0.0;
  for (std::size_t pj = 0; pj < w.size(); ++pj) {
    const double* a = sum + pj * static_cast<std::size_t>(width);
    f += w[pj] * *std::max_element(a, a + width);
  }
  return f;
}

}  // namespace

Codebook PacCodebook(const Rendezvous& env, const std::vector<double>& q, int agent,
                     const std::vector<double>& own_p, const std::vector<double>& partner_p,
                     const std::vector<double>& cell_values, int bits, double tolerance,
                     double gap_fraction, const std::vector<double>* state_weights) {
  const int n = env.num_cells();
  const int k = 1 << bits;
  // The others (every agent but `agent`) act as one partner: its observation is their joint
  // cells (each drawn from partner_p), its action their joint action; for two agents, the
  // partner's cell and action.
  const int others = env.agents() - 1;
  int partner_actions = 1;
  for (int j = 0; j < others; ++j) partner_actions *= kNumActions;
  std::vector<int> cells, partner_cells;
  for (int c = 0; c < n; ++c) {
    if (own_p[c] > 0) cells.push_back(c);
    if (partner_p[c] > 0) partner_cells.push_back(c);
  }
  // partners[pj]: the others' cells in agent order, and their probability.
  std::vector<PerAgent> partners;
  std::vector<double> partner_w;
  {
    std::vector<int> pick(static_cast<std::size_t>(others), 0);
    const auto m = static_cast<int>(partner_cells.size());
    while (m > 0) {
      PerAgent o{};
      double w = 1.0;
      for (int j = 0; j < others; ++j) {
        o[j] = partner_cells[static_cast<std::size_t>(pick[j])];
        w *= partner_p[o[j]];
      }
      partners.push_back(o);
      partner_w.push_back(w);
      int j = others - 1;
      while (j >= 0 && ++pick[j] == m) pick[j--] = 0;
      if (j < 0) break;
    }
  }
  const int nc = static_cast<int>(cells.size()), np = static_cast<int>(partners.size());
  const std::size_t width = static_cast<std::size_t>(np) * partner_actions;
  if (static_cast<double>(width) * nc * 2 * sizeof(double) >
      static_cast<double>(std::size_t{2} << 30))
    throw InputError("pac for " + std::to_string(env.agents()) + " agents on the " +
                     std::to_string(env.grid()) + "x" + std::to_string(env.grid()) +
                     " grid needs " + std::to_string(nc) + " x " + std::to_string(width) +
                     " values, more than 2 GiB");
  // With state weights w(s) (normalized here over the non-terminal states) each state's
  // contribution carries w(s) and the partner's observations weigh 1; otherwise p(o_i) and
  // p(o_-i).
  std::vector<double> weight_of_state, unit_w;
  if (state_weights != nullptr) {
    SAIC_CHECK_EQ(state_weights->size(), static_cast<std::size_t>(env.num_joint_states()));
    double mass = 0.0;
    for (int ci = 0; ci < nc; ++ci)
      for (int pj = 0; pj < np; ++pj) {
        PerAgent all{};
        for (int i = 0, j = 0; i < env.agents(); ++i)
          all[i] = i == agent ? cells[ci] : partners[pj][j++];
        mass += (*state_weights)[env.JointIndexOf(all)];
      }
    SAIC_CHECK(mass > 0.0);
    weight_of_state.assign(state_weights->begin(), state_weights->end());
    for (double& w : weight_of_state) w /= mass;
    unit_w.assign(partner_w.size(), 1.0);
  }
  const std::vector<double>& group_w = state_weights != nullptr ? unit_w : partner_w;
  const int actions = env.num_joint_actions();
  // The joint action of agent's a_i and the others' joint action b (agent order).
  const auto joint = [&](int ai, int b) {
    int a = 0, digit = 0;
    int rest = b, scale = partner_actions / kNumActions;
    for (int i = 0; i < env.agents(); ++i) {
      if (i == agent) {
        digit = ai;
      } else {
        digit = scale > 0 ? rest / scale : rest;
        rest -= digit * scale;
        scale /= kNumActions;
      }
      a = a * kNumActions + digit;
    }
    return a;
  };
  // contribution[c] = p(o_i) max_{a_i} Q(o_i, o_-i, a_i, a_-i), over (o_-i, a_-i).
  std::vector<std::vector<double>> contribution(static_cast<std::size_t>(nc),
                                                std::vector<double>(width, 0.0));
  std::vector<double> row(static_cast<std::size_t>(actions));
  std::vector<int> joint_of(static_cast<std::size_t>(partner_actions) * kNumActions);
  for (int b = 0; b < partner_actions; ++b)
    for (int ai = 0; ai < kNumActions; ++ai)
      joint_of[static_cast<std::size_t>(b) * kNumActions + ai] = joint(ai, b);
  for (int ci = 0; ci < nc; ++ci)
    for (int pj = 0; pj < np; ++pj) {
      const int oi = cells[ci];
      PerAgent all{};
      for (int i = 0, j = 0; i < env.agents(); ++i) all[i] = i == agent ? oi : partners[pj][j++];
      const int s = env.JointIndexOf(all);
      // Near-optimal joint actions count as optimal: within gap_fraction of one step's
      // discount (1 - gamma) of the state's value. This keeps the noise of a learned Q among
      // equally good actions from passing for something the partner must know.
      const double* raw = &q[static_cast<std::size_t>(s) * static_cast<std::size_t>(actions)];
      const double v = *std::max_element(raw, raw + actions);
      const double gap = gap_fraction * (1.0 - env.gamma()) * std::abs(v);
      for (int a = 0; a < actions; ++a) row[a] = raw[a] >= v - gap ? v : raw[a];
      for (int b = 0; b < partner_actions; ++b) {
        double best = -std::numeric_limits<double>::infinity();
        const int* of = &joint_of[static_cast<std::size_t>(b) * kNumActions];
        for (int ai = 0; ai < kNumActions; ++ai) best = std::max(best, row[of[ai]]);
        contribution[ci][static_cast<std::size_t>(pj) * partner_actions + b] =
            (state_weights != nullptr ? weight_of_state[s] : own_p[oi]) * best;
      }
    }
  auto value = [&](const std::vector<double>& sum) {
    return partner_actions == kNumActions
               ? GroupValue<kNumActions>(sum.data(), group_w, partner_actions)
               : GroupValue<0>(sum.data(), group_w, partner_actions);
  };
  // Groups: member lists, summed contributions and values.
  std::vector<std::vector<int>> members(static_cast<std::size_t>(nc));
  std::vector<std::vector<double>> sum = contribution;
  std::vector<double> f(static_cast<std::size_t>(nc));
  double total = 0.0;
  for (int g = 0; g < nc; ++g) {
    members[g] = {g};
    f[g] = value(sum[g]);
    total += f[g];
  }
  // A merge is free when it loses at most `tolerance` of the mean value of one cell, and at
  // most a tenth of what agent i's code is worth to the others at all (the cells apart against
  // one group). The second bound keeps what is free scale-free in K: the states where a code
  // matters (the others all next to the goal) weigh about p^(K-1), so with three or four agents
  // the code's whole worth can fall below a cell's 1e-3, and the merges would go on, free, to
  // one group: no communication (K = 3 with the goal in a corner of 8 x 8, from Q*).
  std::vector<double> everything(width, 0.0);
  for (int g = 0; g < nc; ++g)
    for (std::size_t t = 0; t < width; ++t) everything[t] += sum[g][t];
  const double worth = total - value(everything);
  const double noise = 1e-12 * std::max(1.0, std::abs(total));
  const double free_loss =
      std::min(tolerance * std::abs(total) / nc, std::max(kPacFreeShareOfWorth * worth, noise));
  std::vector<bool> alive(static_cast<std::size_t>(nc), true);
  std::vector<double> merged(width);
  auto loss_of = [&](int g, int h) {
    for (std::size_t t = 0; t < width; ++t) merged[t] = sum[g][t] + sum[h][t];
    return f[g] + f[h] - value(merged);
  };
  std::vector<std::vector<double>> loss(static_cast<std::size_t>(nc),
                                        std::vector<double>(static_cast<std::size_t>(nc), 0.0));
  for (int g = 0; g < nc; ++g)
    for (int h = g + 1; h < nc; ++h) loss[g][h] = loss_of(g, h);
  int groups = nc;
  while (groups > 1) {
    int bg = -1, bh = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int g = 0; g < nc; ++g) {
      if (!alive[g]) continue;
      for (int h = g + 1; h < nc; ++h)
        if (alive[h] && loss[g][h] < best) best = loss[g][h], bg = g, bh = h;
    }
    if (groups <= k && best > free_loss) break;
    for (std::size_t t = 0; t < width; ++t) sum[bg][t] += sum[bh][t];
    f[bg] = value(sum[bg]);
    members[bg].insert(members[bg].end(), members[bh].begin(), members[bh].end());
    members[bh].clear();
    alive[bh] = false;
    --groups;
    for (int h = 0; h < nc; ++h) {
      if (!alive[h] || h == bg) continue;
      const double l = loss_of(std::min(bg, h), std::max(bg, h));
      loss[std::min(bg, h)][std::max(bg, h)] = l;
    }
  }
  // Local search: move one cell to another group while the total value grows.
  std::vector<int> group_of(static_cast<std::size_t>(nc));
  for (int g = 0; g < nc; ++g)
    for (int c : members[g]) group_of[c] = g;
  std::vector<double> without(width), with(width);
  for (int pass = 0; pass < 100; ++pass) {
    bool moved = false;
    for (int c = 0; c < nc; ++c) {
      const int g = group_of[c];
      if (members[g].size() <= 1) continue;
      for (std::size_t t = 0; t < width; ++t) without[t] = sum[g][t] - contribution[c][t];
      const double f_without = value(without);
      int best_h = -1;
      double best_gain = noise;
      for (int h = 0; h < nc; ++h) {
        if (!alive[h] || h == g) continue;
        for (std::size_t t = 0; t < width; ++t) with[t] = sum[h][t] + contribution[c][t];
        const double gain = f_without + value(with) - f[g] - f[h];
        if (gain > best_gain) best_gain = gain, best_h = h;
      }
      if (best_h < 0) continue;
      for (std::size_t t = 0; t < width; ++t) {
        sum[g][t] -= contribution[c][t];
        sum[best_h][t] += contribution[c][t];
      }
      f[g] = value(sum[g]);
      f[best_h] = value(sum[best_h]);
      members[g].erase(std::find(members[g].begin(), members[g].end(), c));
      members[best_h].push_back(c);
      group_of[c] = best_h;
      moved = true;
    }
    if (!moved) break;
  }
  // Number the groups by ascending mean cell value.
  std::vector<std::pair<double, int>> order;
  for (int g = 0; g < nc; ++g) {
    if (!alive[g] || members[g].empty()) continue;
    double w = 0.0, s = 0.0;
    for (int c : members[g]) {
      w += own_p[cells[c]];
      s += own_p[cells[c]] * cell_values[cells[c]];
    }
    order.push_back({s / w, g});
  }
  std::sort(order.begin(), order.end());
  Codebook cb;
  cb.bits = bits;
  cb.code.assign(static_cast<std::size_t>(n), 0);
  for (std::size_t r = 0; r < order.size(); ++r)
    for (int c : members[order[r].second]) cb.code[cells[c]] = static_cast<int>(r);
  // Cells never seen (the goal) take the code whose mean value is nearest to theirs.
  for (int c = 0; c < n; ++c) {
    if (own_p[c] > 0) continue;
    std::size_t best = 0;
    for (std::size_t r = 1; r < order.size(); ++r)
      if (std::abs(order[r].first - cell_values[c]) < std::abs(order[best].first - cell_values[c]))
        best = r;
    cb.code[c] = static_cast<int>(best);
  }
  return cb;
}

double MeanReturn(const std::vector<float>& returns, std::int64_t from, std::int64_t to) {
  SAIC_CHECK(from >= 0 && from < to && to <= static_cast<std::int64_t>(returns.size()));
  double s = 0.0;
  for (std::int64_t e = from; e < to; ++e) s += returns[static_cast<std::size_t>(e)];
  return s / static_cast<double>(to - from);
}

}  // namespace saic
