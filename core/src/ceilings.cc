#include "saic/ceilings.h"

#include <algorithm>
#include <limits>

#include "saic/check.h"
#include "saic/rng.h"
#include "saic/streams.h"

namespace saic {

CeilingBound InformationBound(const Rendezvous& env, const ValueIterationResult& exact,
                              std::span<const Codebook> codebooks) {
  SAIC_CHECK_EQ(codebooks.size(), static_cast<std::size_t>(kNumAgents));
  SAIC_CHECK_EQ(env.agents(), kNumAgents);
  const int n = env.num_cells();
  CeilingBound out;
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
  for (int i = 0; i < kNumAgents; ++i) {
    p.codebook[i] = cb[i];
    p.action[i].resize(static_cast<std::size_t>(env.num_cells() * cb[1 - i].num_codes()));
    for (int& a : p.action[i]) a = static_cast<int>(rng.Below(kNumActions));
  }
  return p;
}

}  // namespace

PlannerResult PlanDecentralized(const Rendezvous& env, std::span<const Codebook> codebooks,
                                const std::vector<DecentralizedPolicy>& starts,
                                const PlannerOptions& options) {
  SAIC_CHECK_EQ(codebooks.size(), static_cast<std::size_t>(kNumAgents));
  SAIC_CHECK_EQ(env.agents(), kNumAgents);
  Rng rng = Rng::Stream(options.seed, kPurposePlanner, 0, 0);
  std::vector<DecentralizedPolicy> all = starts;
  for (int r = 0; r < options.restarts; ++r) all.push_back(RandomPolicy(env, codebooks, rng));
  PlannerResult best;
  best.objective = -std::numeric_limits<double>::infinity();
  int evaluations = 0;
  for (DecentralizedPolicy p : all) {
    for (int i = 0; i < kNumAgents; ++i) {
      SAIC_CHECK(p.codebook[i].code == codebooks[i].code);
      SAIC_CHECK_EQ(p.action[i].size(),
                    static_cast<std::size_t>(env.num_cells() * codebooks[1 - i].num_codes()));
    }
    JointPolicy jp = ToJointPolicy(env, p);
    double j = Evaluate(env, jp);
    ++evaluations;
    const auto spent = [&] {
      return options.max_evaluations > 0 && evaluations >= options.max_evaluations;
    };
    for (int sweep = 0; sweep < options.max_sweeps && !spent(); ++sweep) {
      bool changed = false;
      for (int i = 0; i < kNumAgents && !spent(); ++i)
        for (std::size_t x = 0; x < p.action[i].size() && !spent(); ++x) {
          const int keep = p.action[i][x];
          int best_a = keep;
          double best_j = j;
          for (int a = 0; a < kNumActions; ++a) {
            if (a == keep) continue;
            p.action[i][x] = a;
            const double v = Evaluate(env, ToJointPolicy(env, p));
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
