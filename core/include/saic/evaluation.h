// Exact evaluation of deterministic policies and the exact optimum (rendezvous-spec.md s. 4).
//
// With deterministic policies the joint process over (o_0, o_1) is a Markov chain with one
// successor per state, so V^pi solves V = r + gamma P V over the non-terminal joint states
// (a sparse linear system, solved with Eigen's SparseLU), and equally by following the single
// trajectory from each state until the goal or a cycle (a cycle pays nothing). Both are exact
// for the infinite-horizon objective; the step cap exists only to bound training episodes.
// J^pi averages V^pi over the initial distribution. Value iteration gives Q* and J*.
//
// Over an impaired channel (erasure e, bit flips f, budget C; channel_model.h) the received
// code is random given the sent one, with the closed-form law P(c' | c) below, independently
// per direction and step. The process is then a Markov chain with up to 25 successors per
// state: V(s) = sum_{c0', c1'} P(c0' | c_1(o_1)) P(c1' | c_0(o_0)) (r(s, a) + gamma [s' not
// terminal] V(s')), a_i = pi_i(o_i, c_i'), solved exactly as above (SparseLU).
#pragma once

#include <cstddef>
#include <vector>

#include "saic/channel_model.h"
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
// One codebook and one table per agent of the task (two unless resized; the layout of K
// agents' tables is saic/joint.h's).
struct DecentralizedPolicy {
  std::vector<Codebook> codebook = std::vector<Codebook>(kNumAgents);
  std::vector<std::vector<int>> action = std::vector<std::vector<int>>(kNumAgents);
};

JointPolicy ToJointPolicy(const Rendezvous& env, const DecentralizedPolicy& policy);

// How the linear system (I - gamma P) V = r of a policy is solved. Sparse LU is exact; when moves
// slip each state has up to 25 successors and LU's fill-in makes it ~1000x slower than
// Gauss-Seidel (1.9 s against 1.4 ms at 8 x 8), which sweeps until the sup-norm contraction
// bound (factor <= gamma) puts every V within 1e-12 of the solution.
enum class Solver { kLU, kGaussSeidel };
inline constexpr double kGaussSeidelTolerance = 1e-12;

// J^pi by the sparse linear system; `values` (optional) gets V^pi per joint state.
double EvaluateLinear(const Rendezvous& env, const JointPolicy& policy,
                      std::vector<double>* values = nullptr, Solver solver = Solver::kLU);
// J^pi by following each state's single trajectory.
double EvaluateTrajectory(const Rendezvous& env, const JointPolicy& policy,
                          std::vector<double>* values = nullptr);
// The trajectory walk; when moves slip, the linear system by Gauss-Seidel.
double Evaluate(const Rendezvous& env, const JointPolicy& policy);

// The law of the channel on one direction, as ChannelModel::Carry delivers it: for a code of
// `bits` bits, w = min(bits, C) bits are carried (truncation keeps the w most significant ones);
// with probability e the receiver reads code 0 (erased), otherwise each carried bit is inverted
// independently with probability f:
//   P(c' | c) = e [c' = 0] + (1 - e) f^h (1 - f)^(w - h),  h = popcount(c' xor (c >> (bits - w))).
// Returned row-major: p[c * 2^w + c'], c in [0, 2^bits), c' in [0, 2^w).
std::vector<double> ReceptionProbabilities(int bits, const ChannelParams& channel);

// The same law with a flip probability per carried bit: flip_per_bit[b] for bit b of the
// carried code (b = 0 the least significant; bits beyond the list are never flipped). It says
// which bit's errors a code is sensitive to; the channel model flips every bit alike.
std::vector<double> ReceptionProbabilities(int bits, int budget, double erasure,
                                           const std::vector<double>& flip_per_bit);

// J^pi of a decentralized deterministic policy over the channel `channel` (both directions),
// by the sparse linear system; `values` (optional) gets V^pi per joint state. Agent i's action
// table must cover the codes it can receive: n * 2^min(B_j, C) entries. With e = f = 0 (and
// B_j <= C) this is EvaluateLinear(env, ToJointPolicy(env, policy)).
double EvaluateImpaired(const Rendezvous& env, const DecentralizedPolicy& policy,
                        const ChannelParams& channel, std::vector<double>* values = nullptr);
// The same over the per-bit law above (both directions).
double EvaluateImpairedPerBit(const Rendezvous& env, const DecentralizedPolicy& policy, int budget,
                              double erasure, const std::vector<double>& flip_per_bit,
                              std::vector<double>* values = nullptr);

// J of an arbitrary per-state value vector (over the env.agents() agents' joint states) under
// the initial distribution.
double AverageOverStart(const Rendezvous& env, const std::vector<double>& values);

// Q^pi[joint_state * 5^K + joint_action] of a deterministic joint policy of the env.agents()
// agents: the expected reward of the joint action plus gamma V^pi of where it leads (moves that
// slip included), V^pi by exact evaluation; 0 at states on the goal, as Q* is.
std::vector<double> PolicyQ(const Rendezvous& env, const JointPolicy& policy);

// The discounted occupancy of a joint policy, d(s) = sum_t gamma^t P(s_t = s), from the start
// distribution, over the non-terminal joint states of the env.agents() agents (0 at the others),
// with the slips where moves slip (up to 5^K successors a state): d = p0 + gamma P^T d, summed
// term by term until gamma^t times the probability that the episode is still on is below 1e-12
// (d sums to at most 1 / (1 - gamma)).
std::vector<double> Occupancy(const Rendezvous& env, const JointPolicy& policy);

// Value iteration (Gauss-Seidel sweeps) over the joint states of env.agents() agents; with
// moves that slip each backup mixes the 5^K carried joint actions one agent at a time.
struct ValueIterationResult {
  // Q*[joint_state * 5^K + joint_action] (25 for two agents), 0 at states with an agent on the
  // goal
  std::vector<double> q;
  std::vector<double> v;  // V*[joint_state]
  double optimum = 0.0;   // J*
  int iterations = 0;
};
// The memory value iteration takes (Q* and V*), and the most it may: beyond it (e.g. 4 agents
// on 8 x 8: 16.7 M joint states x 625 joint actions) ValueIteration throws InputError, and J*
// comes from the closed form.
inline constexpr std::size_t kValueIterationMaxBytes = std::size_t{2} << 30;
std::size_t ValueIterationBytes(const Rendezvous& env);
ValueIterationResult ValueIteration(const Rendezvous& env, double tolerance = 1e-13);

}  // namespace saic
