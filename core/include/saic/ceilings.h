// Codebook ceilings: what any decentralized policy can reach with a given codebook pair, from
// above (a proven bound) and from below (the best policy a planner finds).
//
// Bound (the one-step information bound; derivation in docs/results.md, "Codebook ceilings"). For
// any policy pi, V^pi(s) = r(s, pi(s)) + gamma V^pi(s') <= Q*(s, pi(s)), so
//   J^pi <= J* - sum_s p0(s) gap(s, pi(s)),   gap(s, a) = V*(s) - Q*(s, a) >= 0.
// A decentralized pi has a_i = pi_i(o_i, c_j(o_j)). Letting agent j see everything only enlarges
// the policy class, and then the minimum of the loss term separates over agent i's information
// (o_i, c): loss_i = sum_{o_i, c} min_{a_i} sum_{o_j: c_j(o_j) = c} p0(o_i) p0(o_j)
// min_{a_j} gap. Hence J^pi <= J* - max(loss_0, loss_1) for every decentralized policy,
// stationary or not. Moves that slip change nothing in the argument (V^pi(s) = E[r + gamma
// V^pi(s')] <= Q*(s, pi(s)) with the expectation over the slips, and Q* their value iteration's).
//
// Planner: coordinate ascent over the two action tables, each entry set to the action that
// maximises the exactly evaluated J with everything else fixed, sweeping until no entry
// changes, from the given start policies and from seeded random restarts. Each evaluation is
// the exact one of evaluation.h: the trajectory walk without slip, a sparse LU solve with it
// (about 100x slower), which max_evaluations bounds.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "saic/evaluation.h"

namespace saic {

struct CeilingBound {
  double bound = 0.0;                     // upper bound on J
  std::array<double, kNumAgents> loss{};  // loss_i above
};
// Two agents (the codebook of each).
CeilingBound InformationBound(const Rendezvous& env, const ValueIterationResult& exact,
                              std::span<const Codebook> codebooks);

struct PlannerOptions {
  int restarts = 2;  // random starts besides the given ones
  int max_sweeps = 20;
  int max_evaluations = 0;  // > 0: stop sweeping once this many evaluations were made
  std::uint64_t seed = 1;
};
struct PlannerResult {
  DecentralizedPolicy policy;
  double objective = 0.0;
  int evaluations = 0;
};
// `starts` are complete policies for the same codebooks (e.g. the learned one).
PlannerResult PlanDecentralized(const Rendezvous& env, std::span<const Codebook> codebooks,
                                const std::vector<DecentralizedPolicy>& starts,
                                const PlannerOptions& options = {});

}  // namespace saic
