#include "saic/evaluation.h"

#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "saic/check.h"
#include "saic/joint.h"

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

// Where an agent in `cell` that chose `chosen` ends up, with the probabilities of moves that
// slip (environment.h): at most five cells; with no slip only NextCell(cell, chosen), with 1.
void SlipNext(const Rendezvous& env, int cell, int chosen, double p,
              std::vector<std::pair<int, double>>& out) {
  for (int actual = 0; actual < kNumActions; ++actual) {
    const double q = env.SlipProbability(chosen, actual);
    if (q <= 0.0) continue;
    const int next = env.NextCell(cell, actual);
    auto it = std::find_if(out.begin(), out.end(), [&](const auto& x) { return x.first == next; });
    if (it == out.end())
      out.push_back({next, p * q});
    else
      it->second += p * q;
  }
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
  SAIC_CHECK_EQ(env.agents(), kNumAgents);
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
  SAIC_CHECK_EQ(values.size(), static_cast<std::size_t>(env.num_joint_states()));
  const int n = env.num_cells();
  double j = 0.0;
  if (env.agents() == 2) {
    for (int c0 = 0; c0 < n; ++c0)
      for (int c1 = 0; c1 < n; ++c1)
        j += env.StartProbability(c0) * env.StartProbability(c1) * values[env.JointIndex(c0, c1)];
    return j;
  }
  // K agents: the product of the starting probabilities, kept per agent prefix.
  const int k = env.agents(), states = env.num_joint_states();
  std::array<int, kMaxAgents> cells{};
  for (int s = 0; s < states; ++s) {
    env.CellsOf(s, cells);
    double p = 1.0;
    for (int i = 0; i < k && p > 0.0; ++i) p *= env.StartProbability(cells[i]);
    if (p > 0.0) j += p * values[static_cast<std::size_t>(s)];
  }
  return j;
}

namespace {

// Gauss-Seidel on a = I - gamma P (row i: v_i = (r_i - sum_{j != i} a_ij v_j) / a_ii). Each sweep
// is a sup-norm contraction with factor beta <= gamma, so |v - v*| <= beta / (1 - beta) times the
// last sweep's largest change: it stops once that is below kGaussSeidelTolerance.
Eigen::VectorXd GaussSeidel(const Eigen::SparseMatrix<double, Eigen::RowMajor>& a,
                            const Eigen::VectorXd& r, double gamma) {
  const Eigen::Index m = a.rows();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m);
  std::vector<double> diagonal(static_cast<std::size_t>(m), 0.0);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator e(a, i); e; ++e)
      if (e.col() == i) diagonal[static_cast<std::size_t>(i)] = e.value();
  const double stop = kGaussSeidelTolerance * (1.0 - gamma) / std::max(gamma, 1e-300);
  for (int sweep = 0; sweep < 10000000; ++sweep) {
    double change = 0.0;
    for (Eigen::Index i = 0; i < m; ++i) {
      double acc = r[i];
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator e(a, i); e; ++e)
        if (e.col() != i) acc -= e.value() * v[e.col()];
      const double next = acc / diagonal[static_cast<std::size_t>(i)];
      change = std::max(change, std::abs(next - v[i]));
      v[i] = next;
    }
    if (change <= stop) return v;
  }
  SAIC_CHECK(false && "Gauss-Seidel did not converge");
  return v;
}

Eigen::VectorXd SolveLU(int m, const std::vector<Eigen::Triplet<double>>& triplets,
                        const Eigen::VectorXd& r) {
  Eigen::SparseMatrix<double> a(m, m);
  a.setFromTriplets(triplets.begin(), triplets.end());  // duplicates (self loops) are summed
  Eigen::SparseLU<Eigen::SparseMatrix<double>> solver;
  solver.compute(a);
  SAIC_CHECK(solver.info() == Eigen::Success);
  Eigen::VectorXd v = solver.solve(r);
  SAIC_CHECK(solver.info() == Eigen::Success);
  return v;
}

// Solves (I - gamma P) v = r over the m non-terminal states (`index` maps a joint state to
// its row, -1 for terminal ones), fills *values (if given) with v over every joint state
// (0 on terminal ones) and returns J, v averaged over the start distribution; by `method`.
double SolveAndAverage(const Rendezvous& env, int m,
                       const std::vector<Eigen::Triplet<double>>& triplets,
                       const Eigen::VectorXd& r, const std::vector<int>& index,
                       std::vector<double>* values, Solver method) {
  const int states = static_cast<int>(index.size());
  Eigen::VectorXd v;
  if (method == Solver::kGaussSeidel) {
    Eigen::SparseMatrix<double, Eigen::RowMajor> a(m, m);
    a.setFromTriplets(triplets.begin(), triplets.end());  // duplicates (self loops) are summed
    v = GaussSeidel(a, r, env.gamma());
  } else {
    v = SolveLU(m, triplets, r);
  }
  std::vector<double> full(states, 0.0);
  for (int s = 0; s < states; ++s)
    if (index[s] >= 0) full[s] = v[index[s]];
  const double j = AverageOverStart(env, full);
  if (values) *values = std::move(full);
  return j;
}

}  // namespace

double EvaluateLinear(const Rendezvous& env, const JointPolicy& policy, std::vector<double>* values,
                      Solver solver) {
  SAIC_CHECK_EQ(env.agents(), kNumAgents);
  const int n = env.num_cells();
  const int states = n * n;
  SAIC_CHECK_EQ(static_cast<int>(policy.joint_action.size()), states);
  // Unknowns: the non-terminal joint states.
  std::vector<int> index(states, -1);
  int m = 0;
  for (int s = 0; s < states; ++s)
    if (!Terminal(env, s)) index[s] = m++;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(env.slip() > 0.0 ? 26 * m : 2 * m));
  Eigen::VectorXd r = Eigen::VectorXd::Zero(m);
  if (env.slip() == 0.0) {  // one successor per state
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
    return SolveAndAverage(env, m, triplets, r, index, values, solver);
  }
  std::vector<std::pair<int, double>> next0, next1;
  for (int s = 0; s < states; ++s) {
    if (index[s] < 0) continue;
    const int a = policy.joint_action[s];
    SAIC_CHECK(a >= 0 && a < kNumJointActions);
    next0.clear();
    next1.clear();
    SlipNext(env, s / n, JointActionOf(a, 0), 1.0, next0);
    SlipNext(env, s % n, JointActionOf(a, 1), 1.0, next1);
    triplets.emplace_back(index[s], index[s], 1.0);
    for (const auto& [c0, p0] : next0)
      for (const auto& [c1, p1] : next1) {
        const int next = env.JointIndex(c0, c1);
        if (index[next] >= 0)
          triplets.emplace_back(index[s], index[next], -env.gamma() * p0 * p1);
        else
          r[index[s]] += p0 * p1 * RewardInto(env, c0, c1);
      }
  }
  return SolveAndAverage(env, m, triplets, r, index, values, solver);
}

namespace {

// A memoryless channel law: budget C, erasure e, and the flip probability of each carried bit
// (flip[b] for bit b, b = 0 the least significant).
struct Law {
  int budget = 0;
  double erasure = 0.0;
  std::array<double, 31> flip{};
};

Law UniformLaw(const ChannelParams& channel) {
  Validate(channel);
  Law law;
  law.budget = channel.budget;
  law.erasure = channel.erasure;
  law.flip.fill(channel.flip);
  return law;
}

Law PerBitLaw(int budget, double erasure, const std::vector<double>& flip_per_bit) {
  Validate(ChannelParams{.budget = budget, .erasure = erasure});
  SAIC_CHECK_LE(flip_per_bit.size(), std::size_t{31});
  Law law;
  law.budget = budget;
  law.erasure = erasure;
  for (std::size_t b = 0; b < flip_per_bit.size(); ++b) {
    if (!(flip_per_bit[b] >= 0.0 && flip_per_bit[b] <= 1.0))
      throw InputError("flip probability " + std::to_string(flip_per_bit[b]) + " of bit " +
                       std::to_string(b) + " is outside [0,1]");
    law.flip[b] = flip_per_bit[b];
  }
  return law;
}

// Row `code` of the law: P(c' | code) for c' in [0, 2^w), w = min(bits, C).
void ReceptionRow(int code, int bits, const Law& law, double* row) {
  const int w = std::min(bits, law.budget);
  const int carried = code >> (bits - w);
  for (int c = 0; c < (1 << w); ++c) {
    const int flipped = c ^ carried;
    double q = 1.0 - law.erasure;
    for (int b = 0; b < w; ++b) q *= (flipped >> b) & 1 ? law.flip[b] : 1.0 - law.flip[b];
    row[c] = q;
  }
  row[0] += law.erasure;  // an erased message reads as code 0
}

std::vector<double> Reception(int bits, const Law& law) {
  SAIC_CHECK(bits >= 0 && bits <= 16);
  const int w = std::min(bits, law.budget);
  const int sent = 1 << bits, received = 1 << w;
  std::vector<double> p(static_cast<std::size_t>(sent) * received, 0.0);
  for (int c = 0; c < sent; ++c)
    ReceptionRow(c, bits, law, &p[static_cast<std::size_t>(c) * received]);
  return p;
}

double EvaluateOverLaw(const Rendezvous& env, const DecentralizedPolicy& policy, const Law& law,
                       std::vector<double>* values) {
  SAIC_CHECK_EQ(env.agents(), kNumAgents);
  const int n = env.num_cells();
  const int states = n * n;
  // recv[i][o_j]: the codes agent i can read when its partner is in cell o_j, with their
  // probabilities (the zero ones left out).
  std::array<std::vector<std::vector<std::pair<int, double>>>, kNumAgents> recv;
  std::array<int, kNumAgents> received_codes{};
  for (int i = 0; i < kNumAgents; ++i) {
    const Codebook& partner = policy.codebook[1 - i];
    Validate(policy.codebook[i], env);
    const int w = std::min(partner.bits, law.budget);
    received_codes[i] = 1 << w;
    SAIC_CHECK_EQ(static_cast<int>(policy.action[i].size()), n * received_codes[i]);
    std::vector<double> row(static_cast<std::size_t>(received_codes[i]));
    recv[i].resize(static_cast<std::size_t>(n));
    for (int o = 0; o < n; ++o) {
      ReceptionRow(partner.Encode(o), partner.bits, law, row.data());
      for (int c = 0; c < received_codes[i]; ++c)
        if (row[c] > 0.0) recv[i][o].push_back({c, row[c]});
    }
  }
  std::vector<int> index(states, -1);
  int m = 0;
  for (int s = 0; s < states; ++s)
    if (!Terminal(env, s)) index[s] = m++;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(6 * m));
  Eigen::VectorXd r = Eigen::VectorXd::Zero(m);
  // Each agent's next cell given the state: at most five, with their probabilities.
  auto next_cells = [&](int i, int own, int partner, std::vector<std::pair<int, double>>& out) {
    out.clear();
    for (const auto& [code, p] : recv[i][partner]) {
      const int a = policy.action[i][static_cast<std::size_t>(own) * received_codes[i] + code];
      SAIC_CHECK(a >= 0 && a < kNumActions);
      SlipNext(env, own, a, p, out);  // (with no slip: NextCell(own, a) with p)
    }
  };
  std::vector<std::pair<int, double>> next0, next1;
  for (int s = 0; s < states; ++s) {
    if (index[s] < 0) continue;
    const int o0 = s / n, o1 = s % n;
    next_cells(0, o0, o1, next0);
    next_cells(1, o1, o0, next1);
    triplets.emplace_back(index[s], index[s], 1.0);
    for (const auto& [c0, p0] : next0)
      for (const auto& [c1, p1] : next1) {
        const int next = env.JointIndex(c0, c1);
        if (index[next] >= 0)
          triplets.emplace_back(index[s], index[next], -env.gamma() * p0 * p1);
        else
          r[index[s]] += p0 * p1 * RewardInto(env, c0, c1);
      }
  }
  return SolveAndAverage(env, m, triplets, r, index, values,
                         env.slip() > 0.0 ? Solver::kGaussSeidel : Solver::kLU);
}

}  // namespace

std::vector<double> ReceptionProbabilities(int bits, const ChannelParams& channel) {
  return Reception(bits, UniformLaw(channel));
}

std::vector<double> ReceptionProbabilities(int bits, int budget, double erasure,
                                           const std::vector<double>& flip_per_bit) {
  return Reception(bits, PerBitLaw(budget, erasure, flip_per_bit));
}

double EvaluateImpaired(const Rendezvous& env, const DecentralizedPolicy& policy,
                        const ChannelParams& channel, std::vector<double>* values) {
  return EvaluateOverLaw(env, policy, UniformLaw(channel), values);
}

double EvaluateImpairedPerBit(const Rendezvous& env, const DecentralizedPolicy& policy, int budget,
                              double erasure, const std::vector<double>& flip_per_bit,
                              std::vector<double>* values) {
  return EvaluateOverLaw(env, policy, PerBitLaw(budget, erasure, flip_per_bit), values);
}

double EvaluateTrajectory(const Rendezvous& env, const JointPolicy& policy,
                          std::vector<double>* values) {
  SAIC_CHECK(env.slip() == 0.0 && "the trajectory walk needs one successor per state");
  SAIC_CHECK_EQ(env.agents(), kNumAgents);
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
  // Both methods are exact (and cross-checked in the tests); the walk is ~100x faster, and
  // needs the one successor per state that moves without slip give.
  return env.slip() > 0.0 ? EvaluateLinear(env, policy, nullptr, Solver::kGaussSeidel)
                          : EvaluateTrajectory(env, policy);
}

namespace {

// One agent's next cell for each of the five actions.
using NextCells = std::array<std::array<int, kNumActions>, kMaxAgents>;

// The backup of every joint action carried out, qd[a] = r(s, a) + gamma [s' not terminal]
// V(s'), joint actions agent 0 major (for two agents a = JointAction(a0, a1)). K agents, known
// at compile time (environment.h): the digits' loops unroll.
template <int K>
void Backups(const Rendezvous& env, const NextCells& next, const std::vector<double>& v,
             double* qd) {
  constexpr int actions = JointActions(K);
  std::array<int, kMaxAgents> digit{}, cells{};
  for (int a = 0; a < actions; ++a) {
    for (int i = 0; i < K; ++i) cells[i] = next[i][digit[i]];
    qd[a] = env.AnyOnGoal<K>(cells)
                ? env.ArrivalReward<K>(cells)
                : env.gamma() * v[static_cast<std::size_t>(env.JointIndexOf<K>(cells))];
    for (int i = K - 1; i >= 0 && ++digit[i] == kNumActions; --i) digit[i] = 0;  // next a
  }
}

// Moves that slip: q(s, a) = sum_{a'} P(a' | a) qd(s, a'), P(a' | a) = prod_i P(a_i' | a_i)
// (environment.h), mixed one agent at a time from the last to the first, between the buffers
// `in` (the backups of the actions carried out) and `out`; returns the one that holds q.
template <int K>
double* MixSlips(const Rendezvous& env, double* in, double* out) {
  constexpr int actions = JointActions(K);
  double mix[kNumActions][kNumActions];  // mix[chosen][actual]
  for (int c = 0; c < kNumActions; ++c)
    for (int a = 0; a < kNumActions; ++a) mix[c][a] = env.SlipProbability(c, a);
  int stride = 1;  // of agent i's digit
  for (int i = K - 1; i >= 0; --i, stride *= kNumActions) {
    for (int a = 0; a < actions; ++a) {
      const int own = a / stride % kNumActions, base = a - own * stride;
      double acc = 0.0;
      for (int b = 0; b < kNumActions; ++b) acc += mix[own][b] * in[base + b * stride];
      out[a] = acc;
    }
    std::swap(in, out);
  }
  return in;
}

// Q^pi of K agents from V^pi: each joint action's backup, with the slips mixed in where moves
// slip; 0 in the goal's states.
template <int K>
std::vector<double> PolicyQOf(const Rendezvous& env, const std::vector<double>& v) {
  constexpr int actions = JointActions(K);
  const int states = env.num_joint_states();
  const bool slip = env.slip() > 0.0;
  std::vector<double> q(static_cast<std::size_t>(states) * static_cast<std::size_t>(actions), 0.0);
  std::vector<double> qd(static_cast<std::size_t>(actions)), mixed(qd.size());
  std::array<int, kMaxAgents> cells{};
  NextCells next{};
  for (int s = 0; s < states; ++s) {
    env.CellsOf<K>(s, cells);
    if (env.AnyOnGoal<K>(cells)) continue;
    for (int i = 0; i < K; ++i)
      for (int b = 0; b < kNumActions; ++b) next[i][b] = env.NextCell(cells[i], b);
    double* row = &q[static_cast<std::size_t>(s) * static_cast<std::size_t>(actions)];
    if (slip) {
      Backups<K>(env, next, v, qd.data());
      const double* mix = MixSlips<K>(env, qd.data(), mixed.data());
      std::copy(mix, mix + actions, row);
    } else {
      Backups<K>(env, next, v, row);
    }
  }
  return q;
}

}  // namespace

std::vector<double> PolicyQ(const Rendezvous& env, const JointPolicy& policy) {
  if (env.agents() != kNumAgents) {  // K agents: V^pi, then each joint action's backup
    std::vector<double> v;
    EvaluateJoint(env, policy.joint_action, &v);
    return WithAgents(env.agents(), [&](auto k) { return PolicyQOf<decltype(k)::value>(env, v); });
  }
  const int n = env.num_cells();
  const int states = n * n;
  std::vector<double> v;
  if (env.slip() > 0.0)
    EvaluateLinear(env, policy, &v, Solver::kGaussSeidel);
  else
    EvaluateTrajectory(env, policy, &v);
  std::vector<double> q(static_cast<std::size_t>(states) * kNumJointActions, 0.0);
  std::vector<std::pair<int, double>> next0, next1;
  for (int s = 0; s < states; ++s) {
    if (Terminal(env, s)) continue;
    for (int a = 0; a < kNumJointActions; ++a) {
      next0.clear();
      next1.clear();
      SlipNext(env, s / n, JointActionOf(a, 0), 1.0, next0);
      SlipNext(env, s % n, JointActionOf(a, 1), 1.0, next1);
      double acc = 0.0;
      for (const auto& [c0, p0] : next0)
        for (const auto& [c1, p1] : next1) {
          const int next = env.JointIndex(c0, c1);
          acc += p0 * p1 * (Terminal(env, next) ? RewardInto(env, c0, c1) : env.gamma() * v[next]);
        }
      q[static_cast<std::size_t>(s) * kNumJointActions + a] = acc;
    }
  }
  return q;
}

namespace {

// d = sum_t gamma^t m_t over the states, from m_0 = `now`: each step every state s with mass
// m_t(s) > 0 passes it on with spread(s, m_t(s), m_{t+1}, mass), which adds what stays in the
// episode to `mass`; until gamma^t times that mass is below 1e-12 (a policy that never ends
// decays with gamma).
template <typename Spread>
std::vector<double> Discounted(std::vector<double> now, double gamma, Spread spread) {
  std::vector<double> next(now.size()), d(now.size());
  double discount = 1.0;
  for (int t = 0; t < 100000; ++t) {
    double mass = 0.0;
    std::fill(next.begin(), next.end(), 0.0);
    for (std::size_t s = 0; s < now.size(); ++s) {
      if (now[s] <= 0.0) continue;
      d[s] += discount * now[s];
      spread(static_cast<int>(s), now[s], next, mass);
    }
    now.swap(next);
    discount *= gamma;
    if (discount * mass < 1e-12) break;
  }
  return d;
}

// The start distribution over the joint states of K agents: each agent independently at its
// StartProbability; 0 where an agent is on the goal.
std::vector<double> TeamStart(const Rendezvous& env) {
  std::vector<double> start(static_cast<std::size_t>(env.num_joint_states()), 0.0);
  PerAgent cells{};
  for (int s = 0; s < env.num_joint_states(); ++s) {
    env.CellsOf(s, cells);
    if (env.AnyOnGoal(cells)) continue;
    double p = 1.0;
    for (int i = 0; i < env.agents(); ++i) p *= env.StartProbability(cells[i]);
    start[static_cast<std::size_t>(s)] = p;
  }
  return start;
}

// K agents whose moves slip: each agent's move spreads over up to five cells (SlipNext), the
// agents independently, so a state passes its mass to up to 5^K successors.
std::vector<double> OccupancyOfSlippingTeam(const Rendezvous& env, const JointPolicy& policy) {
  const int k = env.agents();
  SAIC_CHECK_EQ(policy.joint_action.size(), static_cast<std::size_t>(env.num_joint_states()));
  PerAgent cells{}, chosen{}, to{}, pick{};
  std::array<std::vector<std::pair<int, double>>, kMaxAgents> moves;
  return Discounted(TeamStart(env), env.gamma(),
                    [&](int s, double m, std::vector<double>& next, double& mass) {
                      env.CellsOf(s, cells);
                      for (int i = k - 1, rest = policy.joint_action[s]; i >= 0;
                           --i, rest /= kNumActions)  // agent 0 most significant
                        chosen[i] = rest % kNumActions;
                      for (int i = 0; i < k; ++i) {
                        moves[i].clear();
                        SlipNext(env, cells[i], chosen[i], 1.0, moves[i]);
                      }
                      pick.fill(0);
                      while (true) {
                        double p = m;
                        for (int i = 0; i < k; ++i) {
                          const auto& [c, q] = moves[i][static_cast<std::size_t>(pick[i])];
                          to[i] = c;
                          p *= q;
                        }
                        if (!env.AnyOnGoal(to)) {
                          next[static_cast<std::size_t>(env.JointIndexOf(to))] += p;
                          mass += p;
                        }
                        int i = k - 1;
                        while (i >= 0 && ++pick[i] == static_cast<int>(moves[i].size()))
                          pick[i--] = 0;
                        if (i < 0) break;
                      }
                    });
}

}  // namespace

std::vector<double> Occupancy(const Rendezvous& env, const JointPolicy& policy) {
  if (env.agents() != kNumAgents && env.slip() > 0.0) return OccupancyOfSlippingTeam(env, policy);
  if (env.agents() != kNumAgents) {  // K agents whose moves do not slip: one successor each
    const int states = env.num_joint_states(), k = env.agents();
    SAIC_CHECK_EQ(policy.joint_action.size(), static_cast<std::size_t>(states));
    std::vector<int> successor(static_cast<std::size_t>(states), -1);  // -1: the episode ends
    PerAgent cells{}, to{};
    for (int s = 0; s < states; ++s) {
      env.CellsOf(s, cells);
      if (env.AnyOnGoal(cells)) continue;
      for (int i = k - 1, rest = policy.joint_action[s]; i >= 0; --i, rest /= kNumActions)
        to[i] = env.NextCell(cells[i], rest % kNumActions);  // agent 0 most significant
      if (!env.AnyOnGoal(to)) successor[s] = env.JointIndexOf(to);
    }
    return Discounted(TeamStart(env), env.gamma(),
                      [&](int s, double m, std::vector<double>& next, double& mass) {
                        if (successor[s] >= 0) next[successor[s]] += m, mass += m;
                      });
  }
  const int n = env.num_cells();
  const int states = n * n;
  SAIC_CHECK_EQ(policy.joint_action.size(), static_cast<std::size_t>(states));
  std::vector<double> start(static_cast<std::size_t>(states), 0.0);
  for (int s = 0; s < states; ++s)
    if (!Terminal(env, s)) start[s] = env.StartProbability(s / n) * env.StartProbability(s % n);
  std::vector<std::pair<int, double>> next0, next1;
  return Discounted(std::move(start), env.gamma(),
                    [&](int s, double m, std::vector<double>& next, double& mass) {
                      const int a = policy.joint_action[s];
                      next0.clear();
                      next1.clear();
                      SlipNext(env, s / n, JointActionOf(a, 0), 1.0, next0);
                      SlipNext(env, s % n, JointActionOf(a, 1), 1.0, next1);
                      for (const auto& [c0, p0] : next0)
                        for (const auto& [c1, p1] : next1) {
                          const int to = env.JointIndex(c0, c1);
                          if (Terminal(env, to)) continue;
                          next[to] += m * p0 * p1;
                          mass += m * p0 * p1;
                        }
                    });
}

namespace {

template <int K>
ValueIterationResult ValueIterationOf(const Rendezvous& env, double tolerance) {
  constexpr int actions = JointActions(K);
  const int states = env.num_joint_states();
  ValueIterationResult res;
  res.q.assign(static_cast<std::size_t>(states) * static_cast<std::size_t>(actions), 0.0);
  res.v.assign(static_cast<std::size_t>(states), 0.0);
  const bool slip = env.slip() > 0.0;
  std::vector<double> qd(static_cast<std::size_t>(actions)), mixed(qd.size());
  std::array<int, kMaxAgents> cells{};
  NextCells next{};
  for (int it = 1; it <= 100000; ++it) {
    double change = 0.0;
    for (int s = 0; s < states; ++s) {
      env.CellsOf<K>(s, cells);
      if (env.AnyOnGoal<K>(cells)) continue;
      for (int i = 0; i < K; ++i)
        for (int b = 0; b < kNumActions; ++b) next[i][b] = env.NextCell(cells[i], b);
      double* q = &res.q[static_cast<std::size_t>(s) * static_cast<std::size_t>(actions)];
      if (slip) {
        Backups<K>(env, next, res.v, qd.data());
        const double* mix = MixSlips<K>(env, qd.data(), mixed.data());
        std::copy(mix, mix + actions, q);
      } else {
        Backups<K>(env, next, res.v, q);
      }
      const double best = *std::max_element(q, q + actions);
      change = std::max(change, std::abs(best - res.v[static_cast<std::size_t>(s)]));
      res.v[static_cast<std::size_t>(s)] = best;  // Gauss-Seidel
    }
    res.iterations = it;
    if (change <= tolerance) break;
  }
  res.optimum = AverageOverStart(env, res.v);
  return res;
}

}  // namespace

std::size_t ValueIterationBytes(const Rendezvous& env) {
  return static_cast<std::size_t>(env.num_joint_states()) *
         (static_cast<std::size_t>(env.num_joint_actions()) + 1) * sizeof(double);
}

ValueIterationResult ValueIteration(const Rendezvous& env, double tolerance) {
  const std::size_t bytes = ValueIterationBytes(env);
  if (bytes > kValueIterationMaxBytes)
    throw InputError("value iteration for " + std::to_string(env.agents()) + " agents on the " +
                     std::to_string(env.grid()) + "x" + std::to_string(env.grid()) + " grid (" +
                     std::to_string(env.num_joint_states()) + " joint states x " +
                     std::to_string(env.num_joint_actions()) + " joint actions) needs " +
                     std::to_string(bytes >> 20) + " MiB, more than the " +
                     std::to_string(kValueIterationMaxBytes >> 20) + " MiB it may take");
  return WithAgents(env.agents(),
                    [&](auto k) { return ValueIterationOf<decltype(k)::value>(env, tolerance); });
}

}  // namespace saic
