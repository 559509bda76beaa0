#include "saic/evaluation.h"

#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "saic/check.h"

namespace saic {
namespace {

bool Terminal(const Rendezvous& env, int s) {
  const int n = env.num_cells();
  return env.IsTerminalCell(s / n) || env.IsTerminalCell(s % n);
}

// Reward of the step that leads into joint state s' (only nonzero when s' is terminal).
double RewardInto(const Rendezvous& env, int c0, int c1) {
  const int arrived = (c0 == env.goal()) + (c1 == env.goal());
  if (arrived == 2) return env.params().reward_both;
  if (arrived == 1) return env.params().reward_one;
  return 0.0;
}

int Successor(const Rendezvous& env, const JointPolicy& policy, int s, int* c0, int* c1) {
  const int n = env.num_cells();
  const int a = policy.joint_action[s];
  SAIC_CHECK(a >= 0 && a < kNumJointActions);
  *c0 = env.NextCell(s / n, JointActionOf(a, 0));
  *c1 = env.NextCell(s % n, JointActionOf(a, 1));
  return env.JointIndex(*c0, *c1);
}

}  // namespace

JointPolicy ToJointPolicy(const Rendezvous& env, const DecentralizedPolicy& policy) {
  const int n = env.num_cells();
  for (int i = 0; i < kNumAgents; ++i) {
    Validate(policy.codebook[i], env);
    const int partner_codes = policy.codebook[1 - i].num_codes();
    SAIC_CHECK_EQ(static_cast<int>(policy.action[i].size()), n * partner_codes);
  }
  JointPolicy jp;
  jp.joint_action.assign(static_cast<std::size_t>(n) * n, JointAction(kStay, kStay));
  const int m0 = policy.codebook[1].num_codes(), m1 = policy.codebook[0].num_codes();
  for (int c0 = 0; c0 < n; ++c0)
    for (int c1 = 0; c1 < n; ++c1) {
      const int a0 = policy.action[0][c0 * m0 + policy.codebook[1].Encode(c1)];
      const int a1 = policy.action[1][c1 * m1 + policy.codebook[0].Encode(c0)];
      jp.joint_action[env.JointIndex(c0, c1)] = JointAction(a0, a1);
    }
  return jp;
}

double AverageOverStart(const Rendezvous& env, const std::vector<double>& values) {
  const int n = env.num_cells();
  double j = 0.0;
  for (int c0 = 0; c0 < n; ++c0)
    for (int c1 = 0; c1 < n; ++c1)
      j += env.StartProbability(c0) * env.StartProbability(c1) * values[env.JointIndex(c0, c1)];
  return j;
}

double EvaluateLinear(const Rendezvous& env, const JointPolicy& policy,
                      std::vector<double>* values) {
  const int n = env.num_cells();
  const int states = n * n;
  SAIC_CHECK_EQ(static_cast<int>(policy.joint_action.size()), states);
  // Unknowns: the non-terminal joint states.
  std::vector<int> index(states, -1);
  int m = 0;
  for (int s = 0; s < states; ++s)
    if (!Terminal(env, s)) index[s] = m++;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(2 * m));
  Eigen::VectorXd r = Eigen::VectorXd::Zero(m);
  for (int s = 0; s < states; ++s) {
    if (index[s] < 0) continue;
    int c0, c1;
    const int next = Successor(env, policy, s, &c0, &c1);
    triplets.emplace_back(index[s], index[s], 1.0);
    if (index[next] >= 0)
      triplets.emplace_back(index[s], index[next], -env.gamma());
    else
      r[index[s]] = RewardInto(env, c0, c1);
  }
  Eigen::SparseMatrix<double> a(m, m);
  a.setFromTriplets(triplets.begin(), triplets.end());  // duplicates (self loops) are summed
  Eigen::SparseLU<Eigen::SparseMatrix<double>> solver;
  solver.compute(a);
  SAIC_CHECK(solver.info() == Eigen::Success);
  const Eigen::VectorXd v = solver.solve(r);
  SAIC_CHECK(solver.info() == Eigen::Success);
  std::vector<double> full(states, 0.0);
  for (int s = 0; s < states; ++s)
    if (index[s] >= 0) full[s] = v[index[s]];
  const double j = AverageOverStart(env, full);
  if (values) *values = std::move(full);
  return j;
}

double EvaluateTrajectory(const Rendezvous& env, const JointPolicy& policy,
                          std::vector<double>* values) {
  const int n = env.num_cells();
  const int states = n * n;
  SAIC_CHECK_EQ(static_cast<int>(policy.joint_action.size()), states);
  enum : char { kUnknown, kOnPath, kDone };
  std::vector<char> mark(states, kUnknown);
  std::vector<double> v(states, 0.0);
  for (int s = 0; s < states; ++s)
    if (Terminal(env, s)) mark[s] = kDone;
  std::vector<int> path;
  for (int start = 0; start < states; ++start) {
    if (mark[start] == kDone) continue;
    path.clear();
    int s = start;
    double last = 0.0;  // the value of the last state on the path
    while (true) {
      mark[s] = kOnPath;
      path.push_back(s);
      int c0, c1;
      const int next = Successor(env, policy, s, &c0, &c1);
      if (Terminal(env, next)) {
        last = RewardInto(env, c0, c1);
        break;
      }
      if (mark[next] == kDone) {
        last = env.gamma() * v[next];
        break;
      }
      if (mark[next] == kOnPath) {  // a cycle that never reaches the goal pays nothing
        last = 0.0;
        break;
      }
      s = next;
    }
    double value = last;
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
      v[*it] = value;
      mark[*it] = kDone;
      value *= env.gamma();
    }
  }
  const double j = AverageOverStart(env, v);
  if (values) *values = std::move(v);
  return j;
}

double Evaluate(const Rendezvous& env, const JointPolicy& policy) {
  // Both methods are exact (and cross-checked in the tests); the walk is ~100x faster.
  return EvaluateTrajectory(env, policy);
}

ValueIterationResult ValueIteration(const Rendezvous& env, double tolerance) {
  const int n = env.num_cells();
  const int states = n * n;
  ValueIterationResult res;
  res.q.assign(static_cast<std::size_t>(states) * kNumJointActions, 0.0);
  res.v.assign(states, 0.0);
  for (int it = 1; it <= 100000; ++it) {
    double change = 0.0;
    for (int s = 0; s < states; ++s) {
      if (Terminal(env, s)) continue;
      double best = -std::numeric_limits<double>::infinity();
      for (int a = 0; a < kNumJointActions; ++a) {
        const int c0 = env.NextCell(s / n, JointActionOf(a, 0));
        const int c1 = env.NextCell(s % n, JointActionOf(a, 1));
        const int next = env.JointIndex(c0, c1);
        const double q = Terminal(env, next) ? RewardInto(env, c0, c1)
                                             : env.gamma() * res.v[next];
        res.q[static_cast<std::size_t>(s) * kNumJointActions + a] = q;
        best = std::max(best, q);
      }
      change = std::max(change, std::abs(best - res.v[s]));
      res.v[s] = best;  // Gauss-Seidel
    }
    res.iterations = it;
    if (change <= tolerance) break;
  }
  res.optimum = AverageOverStart(env, res.v);
  return res;
}

}  // namespace saic
