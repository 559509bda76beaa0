// Exact evaluation of deterministic policies and the exact optimum (rendezvous-spec.md s. 4).
//
// With deterministic policies the joint process over (o_0, o_1) is a Markov chain with one
// successor per state, so V^pi solves V = r + gamma P V over the non-terminal joint states
// (a sparse linear system, solved with Eigen's SparseLU), and equally by following the single
// trajectory from each state until the goal or a cycle (a cycle pays nothing). Both are exact
// for the infinite-horizon objective; the step cap exists only to bound training episodes.
// J^pi averages V^pi over the initial distribution. Value iteration gives Q* and J*.
#pragma once

#include <vector>

#include "saic/codebook.h"
#include "saic/environment.h"

namespace saic {

// A deterministic joint policy: the joint action JointAction(a0, a1) of every joint state
// (index JointIndex(c0, c1)); entries of states with an agent on the goal are ignored.
struct JointPolicy {
  std::vector<int> joint_action;
};

// A decentralized deterministic policy: per agent a codebook and an action table over
// (own cell, received code): action[i][cell * partner_codes + code].
struct DecentralizedPolicy {
  std::array<Codebook, kNumAgents> codebook;
  std::array<std::vector<int>, kNumAgents> action;
};

JointPolicy ToJointPolicy(const Rendezvous& env, const DecentralizedPolicy& policy);

// J^pi by the sparse linear system; `values` (optional) gets V^pi per joint state.
double EvaluateLinear(const Rendezvous& env, const JointPolicy& policy,
                      std::vector<double>* values = nullptr);
// J^pi by following each state's single trajectory.
double EvaluateTrajectory(const Rendezvous& env, const JointPolicy& policy,
                          std::vector<double>* values = nullptr);
double Evaluate(const Rendezvous& env, const JointPolicy& policy);  // the trajectory walk

// J of an arbitrary per-state value vector under the initial distribution.
double AverageOverStart(const Rendezvous& env, const std::vector<double>& values);

struct ValueIterationResult {
  std::vector<double> q;  // Q*[joint_state * 25 + joint_action], 0 at states on the goal
  std::vector<double> v;  // V*[joint_state]
  double optimum = 0.0;   // J*
  int iterations = 0;
};
ValueIterationResult ValueIteration(const Rendezvous& env, double tolerance = 1e-13);

}  // namespace saic
