#include "saic/ceilings.h"

#include <algorithm>
#include <limits>

#include "saic/check.h"
#include "saic/joint.h"
#include "saic/rng.h"
#include "saic/streams.h"

namespace saic {

// K agents: one pass over the joint states, each agent's information (o_i, r_i) accumulating,
// per own action a_i, the start-weighted smallest gap over the others' actions.
CeilingBound InformationBoundOfTeam(const Rendezvous& env, const ValueIterationResult& exact,
                                    std::span<const Codebook> codebooks) {
  const int k = env.agents(), n = env.num_cells(), joint_actions = env.num_joint_actions();
  SAIC_CHECK_EQ(codebooks.size(), static_cast<std::size_t>(k));
  SAIC_CHECK_EQ(exact.v.size(), static_cast<std::size_t>(env.num_joint_states()));
  SAIC_CHECK_EQ(exact.q.size(), exact.v.size() * static_cast<std::size_t>(joint_actions));
  std::vector<int> combinations(static_cast<std::size_t>(k)), place(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    Validate(codebooks[i], env);
    combinations[i] = ReceivedCombinations(codebooks, i);
    place[i] = 1;
    for (int j = i + 1; j < k; ++j) place[i] *= kNumActions;  // agent i's base-5 digit
  }
  // by_info[i][(o_i * R_i + r_i) * 5 + a_i]
  std::vector<std::vector<double>> by_info(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i)
    by_info[i].assign(static_cast<std::size_t>(n) * combinations[i] * kNumActions, 0.0);
  PerAgent cells{};
  std::vector<double> best(static_cast<std::size_t>(k) * kNumActions);
  for (int s = 0; s < env.num_joint_states(); ++s) {
    env.CellsOf(s, cells);
    double w = 1.0;
    for (int i = 0; i < k; ++i) w *= env.StartProbability(cells[i]);
    if (w <= 0.0) continue;
    std::fill(best.begin(), best.end(), std::numeric_limits<double>::infinity());
    const double* q = &exact.q[static_cast<std::size_t>(s) * joint_actions];
    const double v = exact.v[static_cast<std::size_t>(s)];
    for (int a = 0; a < joint_actions; ++a)
      for (int i = 0; i < k; ++i) {
        double& b = best[static_cast<std::size_t>(i * kNumActions + a / place[i] % kNumActions)];
        b = std::min(b, v - q[a]);
      }
    PerAgent codes{};
    for (int j = 0; j < k; ++j) codes[j] = codebooks[j].code[cells[j]];
    for (int i = 0; i < k; ++i) {
      const int r = ReceivedIndex(codebooks, i, codes);
      double* row =
          &by_info[i][(static_cast<std::size_t>(cells[i]) * combinations[i] + r) * kNumActions];
      for (int ai = 0; ai < kNumActions; ++ai)
        row[ai] += w * std::max(0.0, best[static_cast<std::size_t>(i * kNumActions + ai)]);
    }
  }
  CeilingBound out;
  double worst = 0.0;
  for (int i = 0; i < k; ++i) {
    double loss = 0.0;
    for (std::size_t e = 0; e < by_info[i].size(); e += kNumActions)
      loss += *std::min_element(by_info[i].begin() + static_cast<std::ptrdiff_t>(e),
                                by_info[i].begin() + static_cast<std::ptrdiff_t>(e + kNumActions));
    out.loss.push_back(loss);
    worst = std::max(worst, loss);
  }
  out.bound = exact.optimum - worst;
  return out;
}

CeilingBound InformationBound(const Rendezvous& env, const ValueIterationResult& exact,
                              std::span<const Codebook> codebooks) {
  SAIC_CHECK_EQ(codebooks.size(), static_cast<std::size_t>(env.agents()));
  if (exact.v.empty())
    throw InputError("the information bound needs value iteration's Q* of the task, which " +
                     std::to_string(env.agents()) + " agents on " + std::to_string(env.grid()) +
                     " x " + std::to_string(env.grid()) + " do not fit");
  if (env.agents() != kNumAgents) return InformationBoundOfTeam(env, exact, codebooks);
  const int n = env.num_cells();
  CeilingBound out;
  out.loss.assign(kNumAgents, 0.0);
  for (int i = 0; i < kNumAgents; ++i) {
    const int j = 1 - i;
    const Codebook& cj = codebooks[j];
    Validate(cj, env);
    double loss = 0.0;
    for (int oi = 0; oi < n; ++oi) {
      if (env.StartProbability(oi) <= 0) continue;
      // For each code c of the partner: sum over partner cells with that code.
      std::vector<std::array<double, kNumActions>> by_code(static_cast<std::size_t>(cj.num_codes()),
                                                           std::array<double, kNumActions>{});
      for (int oj = 0; oj < n; ++oj) {
        const double w = env.StartProbability(oi) * env.StartProbability(oj);
        if (w <= 0) continue;
        const int s = i == 0 ? env.JointIndex(oi, oj) : env.JointIndex(oj, oi);
        const double* q = &exact.q[static_cast<std::size_t>(s) * kNumJointActions];
        const double v = exact.v[s];
        for (int ai = 0; ai < kNumActions; ++ai) {
          double best_gap = std::numeric_limits<double>::infinity();
          for (int aj = 0; aj < kNumActions; ++aj) {
            const double qa = q[i == 0 ? JointAction(ai, aj) : JointAction(aj, ai)];
            best_gap = std::min(best_gap, v - qa);
          }
          by_code[cj.code[oj]][ai] += w * std::max(0.0, best_gap);
        }
      }
      for (const auto& row : by_code) loss += *std::min_element(row.begin(), row.end());
    }
    out.loss[i] = loss;
  }
  out.bound = exact.optimum - std::max(out.loss[0], out.loss[1]);
  return out;
}

namespace {

DecentralizedPolicy RandomPolicy(const Rendezvous& env, std::span<const Codebook> cb, Rng& rng) {
  DecentralizedPolicy p;
  p.codebook.assign(cb.begin(), cb.end());
  p.action.resize(cb.size());
  for (int i = 0; i < env.agents(); ++i) {
    p.action[i].resize(static_cast<std::size_t>(env.num_cells() * ReceivedCombinations(cb, i)));
    for (int& a : p.action[i]) a = static_cast<int>(rng.Below(kNumActions));
  }
  return p;
}

}  // namespace

PlannerResult PlanDecentralized(const Rendezvous& env, std::span<const Codebook> codebooks,
                                const std::vector<DecentralizedPolicy>& starts,
                                const PlannerOptions& options) {
  const int agents = env.agents();
  SAIC_CHECK_EQ(codebooks.size(), static_cast<std::size_t>(agents));
  Rng rng = Rng::Stream(options.seed, kPurposePlanner, 0, 0);
  std::vector<DecentralizedPolicy> all = starts;
  for (int r = 0; r < options.restarts; ++r) all.push_back(RandomPolicy(env, codebooks, rng));
  PlannerResult best;
  best.objective = -std::numeric_limits<double>::infinity();
  int evaluations = 0;
  for (DecentralizedPolicy p : all) {
    SAIC_CHECK_EQ(p.action.size(), static_cast<std::size_t>(agents));
    for (int i = 0; i < agents; ++i) {
      SAIC_CHECK(p.codebook[i].code == codebooks[i].code);
      SAIC_CHECK_EQ(p.action[i].size(),
                    static_cast<std::size_t>(env.num_cells() * ReceivedCombinations(codebooks, i)));
    }
    double j = ExactObjective(env, p);
    ++evaluations;
    const auto spent = [&] {
      return options.max_evaluations > 0 && evaluations >= options.max_evaluations;
    };
    for (int sweep = 0; sweep < options.max_sweeps && !spent(); ++sweep) {
      bool changed = false;
      for (int i = 0; i < agents && !spent(); ++i)
        for (std::size_t x = 0; x < p.action[i].size() && !spent(); ++x) {
          const int keep = p.action[i][x];
          int best_a = keep;
          double best_j = j;
          for (int a = 0; a < kNumActions; ++a) {
            if (a == keep) continue;
            p.action[i][x] = a;
            const double v = ExactObjective(env, p);
            ++evaluations;
            if (v > best_j + 1e-12) best_j = v, best_a = a;
          }
          p.action[i][x] = best_a;
          if (best_a != keep) changed = true, j = best_j;
        }
      if (!changed) break;
    }
    if (j > best.objective) {
      best.objective = j;
      best.policy = p;
    }
  }
  best.evaluations = evaluations;
  return best;
}

}  // namespace saic
