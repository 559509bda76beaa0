// Tests of the rendezvous environment (rendezvous-spec.md section 1): moves and borders, rewards
// and termination, the step cap, distances, the initial distribution and parameter validation.
#include "saic/environment.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "saic/check.h"
#include "saic/evaluation.h"
#include "saic/rng.h"

namespace saic {
namespace {

// The spec's 1-based cell of column x and row y (both 1-based) on an n x n grid.
int Cell1(int n, int x, int y) { return x + n * (y - 1); }

Rendezvous DefaultEnv() { return Rendezvous(EnvironmentParams{}); }

TEST(EnvironmentTest, DefaultsMatchTheSpec) {
  const Rendezvous env = DefaultEnv();
  EXPECT_EQ(env.grid(), 8);
  EXPECT_EQ(env.num_cells(), 64);
  EXPECT_EQ(env.num_joint_states(), 64 * 64);
  EXPECT_EQ(env.goal(), 21);           // cell 22, 0-based
  EXPECT_EQ(env.x_of(env.goal()), 5);  // x = 6
  EXPECT_EQ(env.y_of(env.goal()), 2);  // y = 3
  EXPECT_EQ(env.CellName(env.goal()), "6,3");
  EXPECT_DOUBLE_EQ(env.gamma(), 0.9);
  EXPECT_DOUBLE_EQ(env.params().reward_one, 1.0);
  EXPECT_DOUBLE_EQ(env.params().reward_both, 10.0);
  EXPECT_EQ(env.params().step_cap, 100);
}

struct MoveCase {
  int x, y;  // 1-based start
  int action;
  int to_x, to_y;  // 1-based result
};

TEST(EnvironmentTest, MovesAndBorders) {
  const Rendezvous env = DefaultEnv();
  const int n = 8;
  const std::vector<MoveCase> cases = {
      // interior
      {4, 4, kRight, 5, 4},
      {4, 4, kLeft, 3, 4},
      {4, 4, kUp, 4, 5},
      {4, 4, kDown, 4, 3},
      {4, 4, kStay, 4, 4},
      // bottom-left corner
      {1, 1, kLeft, 1, 1},
      {1, 1, kDown, 1, 1},
      {1, 1, kRight, 2, 1},
      {1, 1, kUp, 1, 2},
      // bottom-right corner
      {8, 1, kRight, 8, 1},
      {8, 1, kDown, 8, 1},
      {8, 1, kLeft, 7, 1},
      {8, 1, kUp, 8, 2},
      // top-left corner
      {1, 8, kLeft, 1, 8},
      {1, 8, kUp, 1, 8},
      {1, 8, kRight, 2, 8},
      {1, 8, kDown, 1, 7},
      // top-right corner
      {8, 8, kRight, 8, 8},
      {8, 8, kUp, 8, 8},
      {8, 8, kLeft, 7, 8},
      {8, 8, kDown, 8, 7},
      // middle of each border: the move off the grid stays, the move along it does not
      {4, 1, kDown, 4, 1},
      {4, 1, kRight, 5, 1},
      {4, 8, kUp, 4, 8},
      {4, 8, kLeft, 3, 8},
      {1, 4, kLeft, 1, 4},
      {1, 4, kUp, 1, 5},
      {8, 4, kRight, 8, 4},
      {8, 4, kDown, 8, 3},
      // no wrap-around between rows: right from the end of row 1 must not reach row 2
      {8, 2, kRight, 8, 2},
      {1, 3, kLeft, 1, 3},
      // corners stay put on stay
      {1, 1, kStay, 1, 1},
      {8, 8, kStay, 8, 8},
  };
  for (const MoveCase& c : cases) {
    const int from = Cell1(n, c.x, c.y) - 1;
    const int to = Cell1(n, c.to_x, c.to_y) - 1;
    EXPECT_EQ(env.NextCell(from, c.action), to)
        << "from (" << c.x << "," << c.y << ") action " << c.action;
    // The same through Step, for each agent slot, with the partner staying far from the goal.
    for (int agent = 0; agent < kNumAgents; ++agent) {
      JointState s;
      s.cell = {0, 0};
      s.cell[agent] = from;
      PerAgent actions = {kStay, kStay};
      actions[agent] = c.action;
      const StepResult r = env.Step(s, actions);
      EXPECT_EQ(s.cell[agent], to);
      EXPECT_EQ(s.cell[1 - agent], 0);
      EXPECT_EQ(s.step, 1);
      EXPECT_FALSE(r.done());
      EXPECT_EQ(r.reward, 0.0);
    }
  }
}

struct StepCase {
  std::array<int, 2> from;  // 1-based cells
  std::array<int, 2> actions;
  std::array<int, 2> to;  // 1-based cells
  double reward;
  bool terminated;
};

TEST(EnvironmentTest, RewardsAndTermination) {
  // Goal 22 = (6,3). Its neighbours: 21 (5,3), 23 (7,3), 14 (6,2), 30 (6,4).
  const Rendezvous env = DefaultEnv();
  const std::vector<StepCase> cases = {
      // both step on the goal together, from all four sides
      {{21, 23}, {kRight, kLeft}, {22, 22}, 10.0, true},
      {{14, 30}, {kUp, kDown}, {22, 22}, 10.0, true},
      {{21, 14}, {kRight, kUp}, {22, 22}, 10.0, true},
      // exactly one arrives (agent 0, then agent 1), the other moves or stays
      {{21, 1}, {kRight, kStay}, {22, 1}, 1.0, true},
      {{1, 30}, {kUp, kDown}, {9, 22}, 1.0, true},
      {{21, 23}, {kRight, kRight}, {22, 24}, 1.0, true},
      // one arrives while the other stays next to the goal
      {{21, 23}, {kStay, kLeft}, {21, 22}, 1.0, true},
      // nobody arrives: reward 0, the episode goes on
      {{21, 23}, {kStay, kStay}, {21, 23}, 0.0, false},
      {{21, 23}, {kLeft, kRight}, {20, 24}, 0.0, false},
      {{20, 20}, {kRight, kRight}, {21, 21}, 0.0, false},
      // moving towards the goal from two away does not arrive
      {{20, 6}, {kRight, kUp}, {21, 14}, 0.0, false},
  };
  for (const StepCase& c : cases) {
    JointState s;
    s.cell = {c.from[0] - 1, c.from[1] - 1};
    const StepResult r = env.Step(s, {c.actions[0], c.actions[1]});
    EXPECT_EQ(s.cell[0], c.to[0] - 1) << "case from " << c.from[0] << "," << c.from[1];
    EXPECT_EQ(s.cell[1], c.to[1] - 1) << "case from " << c.from[0] << "," << c.from[1];
    EXPECT_EQ(r.reward, c.reward) << "case from " << c.from[0] << "," << c.from[1];
    EXPECT_EQ(r.terminated, c.terminated) << "case from " << c.from[0] << "," << c.from[1];
    EXPECT_FALSE(r.truncated);
    EXPECT_EQ(r.done(), c.terminated);
  }
}

TEST(EnvironmentTest, CustomRewardsAreUsed) {
  EnvironmentParams p;
  p.reward_one = 2.5;
  p.reward_both = 7.0;
  const Rendezvous env(p);
  JointState s;
  s.cell = {20, 22};  // cells 21 and 23
  EXPECT_EQ(env.Step(s, {kRight, kLeft}).reward, 7.0);
  s.cell = {20, 22};
  s.step = 0;
  EXPECT_EQ(env.Step(s, {kRight, kRight}).reward, 2.5);
}

TEST(EnvironmentTest, StepCapTruncates) {
  EnvironmentParams p;
  p.step_cap = 5;
  const Rendezvous env(p);
  JointState s;
  s.cell = {0, 63};
  for (int t = 1; t < 5; ++t) {
    const StepResult r = env.Step(s, {kStay, kStay});
    EXPECT_EQ(s.step, t);
    EXPECT_FALSE(r.done()) << "step " << t;
  }
  const StepResult r = env.Step(s, {kStay, kStay});
  EXPECT_EQ(s.step, 5);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_TRUE(r.done());
  EXPECT_EQ(r.reward, 0.0);
}

TEST(EnvironmentTest, DefaultStepCapIsOneHundred) {
  const Rendezvous env = DefaultEnv();
  JointState s;
  s.cell = {0, 63};
  int steps = 0;
  StepResult r;
  do {
    r = env.Step(s, {kLeft, kRight});  // both push against the border
    ++steps;
  } while (!r.done() && steps < 1000);
  EXPECT_EQ(steps, 100);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
}

TEST(EnvironmentTest, ArrivingOnTheCapStepTerminates) {
  EnvironmentParams p;
  p.step_cap = 1;
  const Rendezvous env(p);
  JointState s;
  s.cell = {20, 22};
  const StepResult r = env.Step(s, {kRight, kLeft});
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.reward, 10.0);
}

TEST(EnvironmentTest, ZeroStepCapNeverTruncates) {
  EnvironmentParams p;
  p.step_cap = 0;
  const Rendezvous env(p);
  JointState s;
  s.cell = {0, 63};
  for (int t = 0; t < 5000; ++t) ASSERT_FALSE(env.Step(s, {kStay, kStay}).done()) << t;
  EXPECT_EQ(s.step, 5000);
}

TEST(EnvironmentTest, Distance) {
  const Rendezvous env = DefaultEnv();
  struct Case {
    int cell1;  // 1-based
    int distance;
  };
  const std::vector<Case> cases = {{22, 0}, {21, 1},  {23, 1}, {14, 1}, {30, 1},
                                   {13, 2}, {31, 2},  {20, 2}, {6, 2},  {1, 7},
                                   {8, 4},  {57, 10}, {64, 7}, {24, 2}, {62, 5}};
  for (const Case& c : cases) EXPECT_EQ(env.Distance(c.cell1 - 1), c.distance) << c.cell1;
  // Against the definition over the whole grid.
  for (int c = 0; c < env.num_cells(); ++c)
    EXPECT_EQ(env.Distance(c), std::abs(c % 8 - 5) + std::abs(c / 8 - 2)) << c;
}

TEST(EnvironmentTest, JointIndexIsAgentZeroMajor) {
  const Rendezvous env = DefaultEnv();
  EXPECT_EQ(env.JointIndex(0, 0), 0);
  EXPECT_EQ(env.JointIndex(0, 1), 1);
  EXPECT_EQ(env.JointIndex(1, 0), 64);
  EXPECT_EQ(env.JointIndex(63, 63), 64 * 64 - 1);
  EXPECT_EQ(JointAction(kUp, kLeft), kUp * kNumActions + kLeft);
  for (int a = 0; a < kNumJointActions; ++a)
    EXPECT_EQ(JointAction(JointActionOf(a, 0), JointActionOf(a, 1)), a);
}

TEST(EnvironmentTest, ResetCoversEveryNonGoalCellAndNeverTheGoal) {
  for (int goal : {22, 1, 64}) {
    EnvironmentParams p;
    p.goal = goal;
    const Rendezvous env(p);
    Rng rng(12345);
    std::vector<int> count(64, 0);
    const int draws = 100000;
    for (int d = 0; d < draws; ++d) {
      const JointState s = env.Reset(rng);
      EXPECT_EQ(s.step, 0);
      for (int i = 0; i < kNumAgents; ++i) {
        ASSERT_GE(s.cell[i], 0);
        ASSERT_LT(s.cell[i], 64);
        ++count[s.cell[i]];
      }
    }
    EXPECT_EQ(count[goal - 1], 0) << "goal " << goal;
    // 200000 cells over 63 cells: about 3175 each, standard deviation about 56.
    for (int c = 0; c < 64; ++c) {
      if (c == goal - 1) continue;
      EXPECT_GT(count[c], 2800) << "goal " << goal << " cell " << c + 1;
      EXPECT_LT(count[c], 3550) << "goal " << goal << " cell " << c + 1;
    }
  }
}

TEST(EnvironmentTest, ResetDrawsTheAgentsIndependently) {
  // The agents may share a cell: with 63 cells that happens in about 1/63 of the resets.
  const Rendezvous env = DefaultEnv();
  Rng rng(7);
  int same = 0;
  const int draws = 100000;
  for (int d = 0; d < draws; ++d) {
    const JointState s = env.Reset(rng);
    same += s.cell[0] == s.cell[1];
  }
  const double p = 1.0 / 63.0;
  const double se = std::sqrt(draws * p * (1 - p));
  EXPECT_NEAR(same, draws * p, 5 * se);
}

TEST(EnvironmentTest, StartProbability) {
  const Rendezvous env = DefaultEnv();
  double total = 0.0;
  for (int c = 0; c < env.num_cells(); ++c) total += env.StartProbability(c);
  EXPECT_NEAR(total, 1.0, 1e-12);
  EXPECT_EQ(env.StartProbability(env.goal()), 0.0);
  EXPECT_DOUBLE_EQ(env.StartProbability(0), 1.0 / 63.0);
}

TEST(EnvironmentTest, SmallestGridWorks) {
  EnvironmentParams p;
  p.grid = 2;
  p.goal = 4;  // (2,2)
  const Rendezvous env(p);
  EXPECT_EQ(env.num_cells(), 4);
  EXPECT_EQ(env.NextCell(0, kUp), 2);
  EXPECT_EQ(env.NextCell(0, kRight), 1);
  EXPECT_EQ(env.NextCell(3, kUp), 3);
  EXPECT_EQ(env.Distance(0), 2);
  Rng rng(3);
  for (int d = 0; d < 1000; ++d) {
    const JointState s = env.Reset(rng);
    EXPECT_NE(s.cell[0], 3);
    EXPECT_NE(s.cell[1], 3);
  }
}

TEST(EnvironmentTest, ValidateRejectsBadParameters) {
  auto with = [](auto edit) {
    EnvironmentParams p;
    edit(p);
    return p;
  };
  const std::vector<EnvironmentParams> bad = {
      with([](EnvironmentParams& p) { p.grid = 1; }),
      with([](EnvironmentParams& p) { p.grid = 0; }),
      with([](EnvironmentParams& p) { p.grid = -3; }),
      with([](EnvironmentParams& p) { p.goal = 0; }),
      with([](EnvironmentParams& p) { p.goal = 65; }),
      with([](EnvironmentParams& p) { p.goal = -1; }),
      with([](EnvironmentParams& p) {
        p.grid = 3;
        p.goal = 10;
      }),
      with([](EnvironmentParams& p) { p.gamma = 1.0; }),
      with([](EnvironmentParams& p) { p.gamma = -0.1; }),
      with([](EnvironmentParams& p) { p.gamma = 1.5; }),
      with([](EnvironmentParams& p) { p.gamma = std::numeric_limits<double>::quiet_NaN(); }),
      with([](EnvironmentParams& p) { p.step_cap = -1; }),
      with([](EnvironmentParams& p) { p.reward_one = std::numeric_limits<double>::infinity(); }),
      with([](EnvironmentParams& p) { p.reward_both = std::numeric_limits<double>::quiet_NaN(); }),
  };
  for (std::size_t i = 0; i < bad.size(); ++i) {
    EXPECT_THROW(Validate(bad[i]), InputError) << "case " << i;
    EXPECT_THROW(Rendezvous{bad[i]}, InputError) << "case " << i;
  }
}

TEST(EnvironmentTest, ValidateAcceptsEdgeParameters) {
  auto ok = [](int grid, int goal, double gamma) {
    EnvironmentParams p;
    p.grid = grid;
    p.goal = goal;
    p.gamma = gamma;
    return p;
  };
  EXPECT_NO_THROW(Validate(ok(2, 1, 0.0)));
  EXPECT_NO_THROW(Validate(ok(2, 4, 0.999)));
  EXPECT_NO_THROW(Validate(ok(8, 64, 0.9)));
  EXPECT_NO_THROW(Validate(ok(3, 9, 0.5)));
}

}  // namespace
}  // namespace saic

namespace saic {
namespace {

// A weighted initial distribution: sampling follows the weights, the goal is never drawn, and
// value iteration still agrees with the closed form averaged over those weights.
TEST(StartWeights, SamplingAndOptimumFollowTheWeights) {
  EnvironmentParams p;
  p.grid = 4;
  p.goal = 6;
  p.start_weights.assign(16, 0.0);
  p.start_weights[0] = 3.0;   // cell 1
  p.start_weights[15] = 1.0;  // cell 16
  const Rendezvous env(p);
  EXPECT_DOUBLE_EQ(env.StartProbability(0), 0.75);
  EXPECT_DOUBLE_EQ(env.StartProbability(15), 0.25);
  EXPECT_DOUBLE_EQ(env.StartProbability(5), 0.0);
  Rng rng(5);
  int first = 0, last = 0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const int c = env.SampleStartCell(rng);
    ASSERT_TRUE(c == 0 || c == 15) << c;
    (c == 0 ? first : last) += 1;
  }
  EXPECT_NEAR(static_cast<double>(first) / n, 0.75, 0.01);
  // Cell 1 is 2 from the goal (x=2, y=2), cell 16 is 4: J* = sum p p' 10 gamma^(max - 1).
  const double g = 0.9;
  const double expected =
      0.75 * 0.75 * 10 * g + 2 * 0.75 * 0.25 * 10 * g * g * g + 0.25 * 0.25 * 10 * g * g * g;
  EXPECT_NEAR(env.ClosedFormOptimum(), expected, 1e-12);
  EXPECT_NEAR(ValueIteration(env).optimum, expected, 1e-9);
}

TEST(StartWeights, BadWeightsAreRefused) {
  EnvironmentParams p;
  p.grid = 3;
  p.goal = 5;
  p.start_weights.assign(8, 1.0);  // wrong size
  EXPECT_THROW(Validate(p), InputError);
  p.start_weights.assign(9, 1.0);  // goal weighted
  EXPECT_THROW(Validate(p), InputError);
  p.start_weights[4] = 0.0;
  p.start_weights[2] = -1.0;  // negative
  EXPECT_THROW(Validate(p), InputError);
  p.start_weights.assign(9, 0.0);  // all zero
  EXPECT_THROW(Validate(p), InputError);
  p.start_weights[0] = 2.0;
  EXPECT_NO_THROW(Validate(p));
}

}  // namespace
}  // namespace saic
