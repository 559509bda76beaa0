// Benchmarks of the exact evaluation and of the codebook builders (N = 8, goal 22).
// items_per_second counts, per benchmark:
//   BM_ValueIteration       joint state-action backups (4096 states x 25 actions per sweep)
//   BM_EvaluateLinear/...   joint states evaluated (4096 per call)
//   BM_EvaluateTrajectory   joint states evaluated (4096 per call)
//   BM_KMedian              points partitioned (64 per call)
//   BM_Pac/<B>              codebooks built (2 per call: one per agent)
// and a calls/s counter.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "saic/environment.h"
#include "saic/evaluation.h"
#include "saic/experiment.h"
#include "saic/quantizer.h"
#include "saic/rng.h"

namespace {

using saic::JointPolicy;
using saic::Rendezvous;
using saic::Rng;

const Rendezvous& Env() {
  static const Rendezvous env{saic::EnvironmentParams{}};
  return env;
}

void CountCalls(benchmark::State& state, std::int64_t items_per_call) {
  state.SetItemsProcessed(state.iterations() * items_per_call);
  state.counters["calls/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_ValueIteration(benchmark::State& state) {
  const Rendezvous& env = Env();
  std::int64_t backups = 0;
  int iterations = 0;
  for (auto _ : state) {
    saic::ValueIterationResult r = saic::ValueIteration(env);
    benchmark::DoNotOptimize(r.optimum);
    iterations = r.iterations;
    backups +=
        static_cast<std::int64_t>(r.iterations) * env.num_joint_states() * saic::kNumJointActions;
  }
  state.SetItemsProcessed(backups);
  state.counters["calls/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["sweeps"] = iterations;
}
BENCHMARK(BM_ValueIteration)->Unit(benchmark::kMillisecond);

// The joint policies to evaluate: 0 = random (seeded, may cycle), 1 = optimal (greedy in Q*).
JointPolicy MakePolicy(int kind) {
  const Rendezvous& env = Env();
  JointPolicy p;
  p.joint_action.resize(static_cast<std::size_t>(env.num_joint_states()));
  if (kind == 0) {
    Rng rng(42);
    for (int& a : p.joint_action) a = static_cast<int>(rng.Below(saic::kNumJointActions));
  } else {
    static const saic::ValueIterationResult vi = saic::ValueIteration(env);
    for (int s = 0; s < env.num_joint_states(); ++s) {
      int best = 0;
      for (int a = 1; a < saic::kNumJointActions; ++a)
        if (vi.q[s * saic::kNumJointActions + a] > vi.q[s * saic::kNumJointActions + best])
          best = a;
      p.joint_action[s] = best;
    }
  }
  return p;
}

void BM_EvaluateLinear(benchmark::State& state) {
  const JointPolicy policy = MakePolicy(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const double j = saic::EvaluateLinear(Env(), policy);
    benchmark::DoNotOptimize(j);
  }
  CountCalls(state, Env().num_joint_states());
}
BENCHMARK(BM_EvaluateLinear)->ArgName("optimal")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_EvaluateTrajectory(benchmark::State& state) {
  const JointPolicy policy = MakePolicy(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const double j = saic::EvaluateTrajectory(Env(), policy);
    benchmark::DoNotOptimize(j);
  }
  CountCalls(state, Env().num_joint_states());
}
BENCHMARK(BM_EvaluateTrajectory)->ArgName("optimal")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// 64 distinct random values, uniform weights, k = 4 (the worst case of the exact DP: no ties).
void BM_KMedian(benchmark::State& state) {
  constexpr int kPoints = 64;
  std::vector<double> values(kPoints), weights(kPoints, 1.0 / kPoints);
  Rng rng(7);
  for (double& v : values) v = 10.0 * rng.Uniform();
  for (auto _ : state) {
    saic::Partition p = saic::KMedian(values, weights, 4);
    benchmark::DoNotOptimize(p.cost);
  }
  CountCalls(state, kPoints);
}
BENCHMARK(BM_KMedian)->Unit(benchmark::kMicrosecond);

// The pac codebook pair at B bits from the exact Q* (q_source exact, uniform p).
void BM_Pac(benchmark::State& state) {
  saic::ExperimentParams params;
  params.q_source = saic::QSource::kExact;
  params.episodes = 1000;  // the centralized run below is only a required argument
  static const saic::Experiment experiment(params);
  static const saic::CentralizedRun centralized = experiment.RunCentralized(1);
  const int bits = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto cb = experiment.Codebooks(saic::Scheme::kPac, bits, &centralized, nullptr);
    benchmark::DoNotOptimize(cb[0].code.data());
    benchmark::DoNotOptimize(cb[1].code.data());
  }
  CountCalls(state, saic::kNumAgents);
}
BENCHMARK(BM_Pac)->ArgName("bits")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
