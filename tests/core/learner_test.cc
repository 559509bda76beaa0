// Tests of the tabular Q-learner (rendezvous-spec.md section 3): UCB exploration and its
// variants, tie-breaking, the Q-learning, hysteretic and lenient updates, the epsilon schedule,
// the greedy tail, and parameter validation.
#include "saic/learner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "saic/check.h"
#include "saic/rng.h"

namespace saic {
namespace {

LearnerParams Ucb(double c, TieBreak ties = TieBreak::kRandom) {
  LearnerParams p;
  p.exploration = Exploration::kUcb;
  p.ucb_c = c;
  p.ties = ties;
  return p;
}

LearnerParams Epsilon(double start, double end, double fraction) {
  LearnerParams p;
  p.exploration = Exploration::kEpsilonGreedy;
  p.epsilon_start = start;
  p.epsilon_end = end;
  p.epsilon_decay_fraction = fraction;
  return p;
}

TEST(LearnerTest, StartsFromQInit) {
  LearnerParams p;
  p.q_init = 2.5;
  const TabularQ q(3, 4, p, 10);
  EXPECT_EQ(q.num_states(), 3);
  EXPECT_EQ(q.num_actions(), 4);
  ASSERT_EQ(q.q_values().size(), 12u);
  for (double v : q.q_values()) EXPECT_EQ(v, 2.5);
  for (double n : q.visit_counts()) EXPECT_EQ(n, 0.0);
  EXPECT_EQ(q.steps(), 0);
}

TEST(LearnerTest, UcbTriesEveryActionFirst) {
  for (TieBreak ties : {TieBreak::kRandom, TieBreak::kLowestIndex}) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      TabularQ q(1, 5, Ucb(12.5, ties), 100);
      // The untried actions look worse than anything tried, and still win.
      q.set_q_values({-5, -5, -5, -5, -5});
      Rng rng(seed);
      std::vector<int> order;
      for (int t = 0; t < 5; ++t) {
        const int a = q.Act(0, 0, rng);
        order.push_back(a);
        q.Update(0, a, 10.0, 0, true, rng);
      }
      EXPECT_EQ(std::set<int>(order.begin(), order.end()).size(), 5u) << "seed " << seed;
      if (ties == TieBreak::kLowestIndex) {
        EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
      }
      EXPECT_EQ(q.steps(), 5);
      for (int a = 0; a < 5; ++a) EXPECT_EQ(q.visits(0, a), 1.0);
    }
  }
}

TEST(LearnerTest, UcbTiesAreRandom) {
  // Two untried actions: over many seeds both are picked first, about equally often.
  int first[2] = {0, 0};
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    TabularQ q(1, 2, Ucb(1.0), 10);
    Rng rng(seed);
    ++first[q.Act(0, 0, rng)];
  }
  EXPECT_GT(first[0], 140);
  EXPECT_GT(first[1], 140);
}

TEST(LearnerTest, UcbLowestIndexTies) {
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    TabularQ q(1, 3, Ucb(1.0, TieBreak::kLowestIndex), 10);
    Rng rng(seed);
    EXPECT_EQ(q.Act(0, 0, rng), 0);
  }
}

// One state, two actions: action 0 tried once with Q = 0, action 1 tried 100 times with Q = 1.
// With c = 1 the scores are sqrt(ln t) and 1 + sqrt(ln t) / 10, so action 0 wins from t = 4.
TabularQ BonusLearner(const LearnerParams& p) {
  LearnerParams params = p;
  params.alpha = 1.0;
  TabularQ q(1, 2, params, 10);
  Rng rng(1);
  q.Update(0, 0, 0.0, 0, true, rng);
  for (int i = 0; i < 100; ++i) q.Update(0, 1, 1.0, 0, true, rng);
  return q;
}

TEST(LearnerTest, UcbBonusGrowsWithLogT) {
  TabularQ q = BonusLearner(Ucb(1.0));
  Rng rng(1);
  EXPECT_EQ(q.Act(0, 0, rng), 1);  // t = 1: no bonus
  EXPECT_EQ(q.Act(0, 0, rng), 1);  // t = 2
  EXPECT_EQ(q.Act(0, 0, rng), 1);  // t = 3: 1.048 < 1.105
  EXPECT_EQ(q.Act(0, 0, rng), 0);  // t = 4: 1.177 > 1.118
}

TEST(LearnerTest, UcbLogTPlusOne) {
  LearnerParams p = Ucb(1.0);
  p.ucb_log_t_plus_one = true;
  TabularQ q = BonusLearner(p);
  Rng rng(1);
  EXPECT_EQ(q.Act(0, 0, rng), 1);  // ln 2
  EXPECT_EQ(q.Act(0, 0, rng), 1);  // ln 3
  EXPECT_EQ(q.Act(0, 0, rng), 0);  // ln 4
}

TEST(LearnerTest, UcbWithoutBonusIsGreedy) {
  TabularQ q = BonusLearner(Ucb(0.0));
  Rng rng(1);
  for (int t = 0; t < 100; ++t) EXPECT_EQ(q.Act(0, 0, rng), 1);
}

TEST(LearnerTest, CountInitMeansNoActionIsUntried) {
  LearnerParams p = Ucb(1.0, TieBreak::kLowestIndex);
  p.count_init = 1.0;
  TabularQ q(1, 5, p, 10);
  q.set_q_values({0, 2, 0, 0, 0});
  Rng rng(1);
  EXPECT_EQ(q.Act(0, 0, rng), 1);  // ln 1 = 0: Q decides, not "untried first"
  EXPECT_EQ(q.visits(0, 3), 1.0);
  // Without count_init the untried action 0 would win.
  TabularQ plain(1, 5, Ucb(1.0, TieBreak::kLowestIndex), 10);
  plain.set_q_values({0, 2, 0, 0, 0});
  EXPECT_EQ(plain.Act(0, 0, rng), 0);
}

TEST(LearnerTest, GreedyTiesAreUniformAmongTheBest) {
  LearnerParams p;
  p.exploration = Exploration::kGreedy;
  TabularQ q(1, 5, p, 10);
  q.set_q_values({1, 0, 1, 0.5, 1});
  Rng rng(3);
  std::vector<int> count(5, 0);
  const int n = 30000;
  for (int t = 0; t < n; ++t) ++count[q.Act(0, 0, rng)];
  EXPECT_EQ(count[1], 0);
  EXPECT_EQ(count[3], 0);
  const double se = std::sqrt(n * (1.0 / 3) * (2.0 / 3));
  for (int a : {0, 2, 4}) EXPECT_NEAR(count[a], n / 3.0, 5 * se) << a;
  // The same through Greedy and GreedyPolicy.
  std::set<int> seen;
  for (int t = 0; t < 200; ++t) seen.insert(q.Greedy(0, rng));
  EXPECT_EQ(seen, (std::set<int>{0, 2, 4}));
}

TEST(LearnerTest, GreedyLowestIndexTies) {
  LearnerParams p;
  p.exploration = Exploration::kGreedy;
  p.ties = TieBreak::kLowestIndex;
  TabularQ q(2, 5, p, 10);
  q.set_q_values({0, 1, 0, 1, 1, /*state 1*/ 3, 3, 3, 3, 3});
  Rng rng(3);
  for (int t = 0; t < 100; ++t) {
    EXPECT_EQ(q.Act(0, 0, rng), 1);
    EXPECT_EQ(q.Act(1, 0, rng), 0);
  }
  EXPECT_EQ(q.GreedyPolicy(rng), (std::vector<int>{1, 0}));
  EXPECT_EQ(q.MaxQ(0), 1.0);
  EXPECT_EQ(q.MaxQ(1), 3.0);
}

TEST(LearnerTest, QLearningUpdate) {
  LearnerParams p;
  p.alpha = 0.1;
  p.gamma = 0.9;
  TabularQ q(2, 3, p, 10);
  q.set_q_values({0, 0, 0, /*state 1*/ 4, 7, -2});
  Rng rng(1);
  // Non-terminal: Q(0,1) += 0.1 (2 + 0.9 * 7 - 0).
  q.Update(0, 1, 2.0, 1, false, rng);
  EXPECT_NEAR(q.q(0, 1), 0.1 * (2.0 + 0.9 * 7.0), 1e-12);
  // Again from the new value.
  const double before = q.q(0, 1);
  q.Update(0, 1, 2.0, 1, false, rng);
  EXPECT_NEAR(q.q(0, 1), before + 0.1 * (2.0 + 6.3 - before), 1e-12);
  EXPECT_EQ(q.visits(0, 1), 2.0);
  EXPECT_EQ(q.visits(0, 0), 0.0);
}

TEST(LearnerTest, TerminalUpdateDropsTheBootstrap) {
  LearnerParams p;
  p.alpha = 0.07;
  TabularQ q(2, 5, p, 10);
  std::vector<double> init(10, 0.0);
  for (int a = 0; a < 5; ++a) init[5 + a] = 100.0;  // the "next" state looks very valuable
  q.set_q_values(init);
  Rng rng(1);
  q.Update(0, 2, 10.0, 1, true, rng);
  EXPECT_NEAR(q.q(0, 2), 0.07 * 10.0, 1e-12);
  // The same step without the terminal flag bootstraps.
  q.Update(0, 3, 10.0, 1, false, rng);
  EXPECT_NEAR(q.q(0, 3), 0.07 * (10.0 + 0.9 * 100.0), 1e-12);
}

TEST(LearnerTest, HystereticUsesBetaOnNegativeErrors) {
  LearnerParams p;
  p.update = UpdateRule::kHysteretic;
  p.alpha = 0.2;
  p.hysteretic_beta = 0.005;
  TabularQ q(1, 2, p, 10);
  q.set_q_values({1.0, 1.0});
  Rng rng(1);
  q.Update(0, 0, 0.0, 0, true, rng);  // TD error -1
  EXPECT_NEAR(q.q(0, 0), 1.0 - 0.005, 1e-12);
  q.Update(0, 1, 3.0, 0, true, rng);  // TD error +2
  EXPECT_NEAR(q.q(0, 1), 1.0 + 0.2 * 2.0, 1e-12);
  // Plain Q-learning takes the full alpha on the negative error.
  LearnerParams plain = p;
  plain.update = UpdateRule::kQLearning;
  TabularQ r(1, 2, plain, 10);
  r.set_q_values({1.0, 1.0});
  r.Update(0, 0, 0.0, 0, true, rng);
  EXPECT_NEAR(r.q(0, 0), 1.0 - 0.2, 1e-12);
}

TEST(LearnerTest, LenientIgnoresMostNegativeErrorsWhileHot) {
  // Temperature 1 and k = 2: a negative error is applied with probability exp(-2).
  LearnerParams p;
  p.update = UpdateRule::kLenient;
  p.alpha = 0.5;
  p.lenient_k = 2.0;
  p.lenient_t_max = 1.0;
  Rng rng(5);
  const int n = 20000;
  int applied = 0;
  for (int i = 0; i < n; ++i) {
    TabularQ q(1, 1, p, 10);
    q.set_q_values({1.0});
    q.Update(0, 0, 0.0, 0, true, rng);
    if (q.q(0, 0) != 1.0) {
      EXPECT_NEAR(q.q(0, 0), 0.5, 1e-12);
      ++applied;
    }
  }
  const double pa = std::exp(-2.0);
  EXPECT_NEAR(applied, n * pa, 5 * std::sqrt(n * pa * (1 - pa)));
  // Positive errors always apply.
  TabularQ q(1, 1, p, 10);
  q.Update(0, 0, 2.0, 0, true, rng);
  EXPECT_NEAR(q.q(0, 0), 1.0, 1e-12);
}

TEST(LearnerTest, LenientCoolsDownToPlainQLearning) {
  // With a fast decay the temperature reaches ~0 and every negative error applies.
  LearnerParams p;
  p.update = UpdateRule::kLenient;
  p.alpha = 0.5;
  p.lenient_decay = 0.01;
  TabularQ q(1, 1, p, 10);
  Rng rng(5);
  for (int i = 0; i < 20; ++i) q.Update(0, 0, 1.0, 0, true, rng);  // positive: cools it down
  const double before = q.q(0, 0);
  ASSERT_GT(before, 0.99);
  q.Update(0, 0, 0.0, 0, true, rng);
  EXPECT_NEAR(q.q(0, 0), 0.5 * before, 1e-12);
}

// Fraction of non-greedy actions at one episode, greedy action 0 of 5.
double NonGreedyRate(TabularQ& q, std::int64_t episode, Rng& rng, int n) {
  int other = 0;
  for (int t = 0; t < n; ++t) other += q.Act(0, episode, rng) != 0;
  return static_cast<double>(other) / n;
}

TEST(LearnerTest, EpsilonScheduleDecaysLinearly) {
  TabularQ q(1, 5, Epsilon(1.0, 0.0, 0.5), 1000);  // epsilon 1 -> 0 over episodes 0..500
  q.set_q_values({1, 0, 0, 0, 0});
  Rng rng(9);
  const int n = 20000;
  // A random action is non-greedy 4 times out of 5.
  struct Point {
    std::int64_t episode;
    double epsilon;
  };
  for (const Point pt : {Point{0, 1.0}, Point{125, 0.75}, Point{250, 0.5}, Point{400, 0.2}}) {
    const double expected = 0.8 * pt.epsilon;
    const double se = std::sqrt(expected * (1 - expected) / n);
    EXPECT_NEAR(NonGreedyRate(q, pt.episode, rng, n), expected, 5 * se + 1e-9)
        << "episode " << pt.episode;
  }
  EXPECT_EQ(NonGreedyRate(q, 500, rng, n), 0.0);
  EXPECT_EQ(NonGreedyRate(q, 999, rng, n), 0.0);
}

TEST(LearnerTest, EpsilonStaysAtItsEndValue) {
  TabularQ q(1, 5, Epsilon(1.0, 0.25, 0.1), 1000);
  q.set_q_values({1, 0, 0, 0, 0});
  Rng rng(10);
  const int n = 20000;
  const double expected = 0.8 * 0.25;
  const double se = std::sqrt(expected * (1 - expected) / n);
  EXPECT_NEAR(NonGreedyRate(q, 100, rng, n), expected, 5 * se);
  EXPECT_NEAR(NonGreedyRate(q, 900, rng, n), expected, 5 * se);
  // No decay horizon: the end value from the start.
  TabularQ flat(1, 5, Epsilon(1.0, 0.25, 0.0), 1000);
  flat.set_q_values({1, 0, 0, 0, 0});
  EXPECT_NEAR(NonGreedyRate(flat, 0, rng, n), expected, 5 * se);
}

// epsilon_visits V: a state left n times so far explores with epsilon >= min(1, V / n), on top
// of the episode's schedule (here 0, so only the floor explores), and each state has its own n.
TEST(LearnerTest, EpsilonVisitsExploresARarelyLeftState) {
  LearnerParams p = Epsilon(0.0, 0.0, 0.0);
  p.epsilon_visits = 100.0;
  TabularQ q(2, 5, p, 10);
  q.set_q_values({1, 0, 0, 0, 0, 1, 0, 0, 0, 0});
  Rng rng(11);
  // Acting alone counts nothing: n stays 0, so state 0 explores at every step.
  const int n = 20000;
  const double all = 0.8, se_all = std::sqrt(all * (1 - all) / n);
  EXPECT_NEAR(NonGreedyRate(q, 0, rng, n), all, 5 * se_all);
  // Left 400 times (updates from state 0): epsilon 100 / 400 there; state 1 still explores.
  for (int k = 0; k < 400; ++k) q.Update(0, 0, 1.0, 0, true, rng);
  EXPECT_EQ(q.state_visits(0), 400.0);
  EXPECT_EQ(q.state_visits(1), 0.0);
  const double quarter = 0.8 * 0.25, se = std::sqrt(quarter * (1 - quarter) / n);
  EXPECT_NEAR(NonGreedyRate(q, 0, rng, n), quarter, 5 * se);
  int non_greedy = 0;
  for (int k = 0; k < n; ++k) non_greedy += q.Act(1, 0, rng) != 0;
  EXPECT_NEAR(static_cast<double>(non_greedy) / n, all, 5 * se_all);
  // The schedule's epsilon wins where it is larger than the floor.
  LearnerParams high = Epsilon(0.5, 0.5, 0.0);
  high.epsilon_visits = 100.0;
  TabularQ h(1, 5, high, 10);
  h.set_q_values({1, 0, 0, 0, 0});
  for (int k = 0; k < 400; ++k) h.Update(0, 0, 1.0, 0, true, rng);
  EXPECT_NEAR(NonGreedyRate(h, 0, rng, n), 0.8 * 0.5, 5 * std::sqrt(0.4 * 0.6 / n));
  // Off by default: no counts kept, and a state left once acts greedily under epsilon 0.
  TabularQ off(1, 5, Epsilon(0.0, 0.0, 0.0), 10);
  off.set_q_values({1, 0, 0, 0, 0});
  off.Update(0, 0, 1.0, 0, true, rng);
  EXPECT_EQ(off.state_visits(0), 0.0);
  EXPECT_EQ(NonGreedyRate(off, 0, rng, 2000), 0.0);
}

// A restored table rebuilds each state's visits from its counts and goes on as the original.
TEST(LearnerTest, EpsilonVisitsSurviveARestore) {
  LearnerParams p = Epsilon(1.0, 0.0, 0.5);
  p.epsilon_visits = 20.0;
  p.alpha = 0.5;
  TabularQ a(3, 5, p, 100);
  Rng rng(12);
  int x = 0;
  const auto step = [&](TabularQ& q, Rng& r, std::int64_t episode) {
    const int act = q.Act(x, episode, r);
    const int next = (x + act) % 3;
    q.Update(x, act, act == 2 ? 1.0 : 0.0, next, act == 4, r);
    x = next;
  };
  for (int k = 0; k < 300; ++k) step(a, rng, k / 5);
  TabularQ b(3, 5, p, 100);
  b.Restore(a.snapshot());
  for (int s = 0; s < 3; ++s) EXPECT_EQ(b.state_visits(s), a.state_visits(s)) << s;
  EXPECT_GT(a.state_visits(0) + a.state_visits(1) + a.state_visits(2), 299.0);
  Rng ra(13), rb(13);
  const int x0 = x;
  std::vector<int> path_a, path_b;
  for (int k = 0; k < 500; ++k) {
    step(a, ra, 60 + k / 5);
    path_a.push_back(x);
  }
  x = x0;
  for (int k = 0; k < 500; ++k) {
    step(b, rb, 60 + k / 5);
    path_b.push_back(x);
  }
  EXPECT_EQ(path_a, path_b);
  EXPECT_EQ(a.q_values(), b.q_values());
}

TEST(LearnerTest, GreedyTailActsGreedily) {
  LearnerParams p = Epsilon(1.0, 1.0, 1.0);  // always random before the tail
  p.greedy_tail_fraction = 0.1;
  TabularQ q(1, 5, p, 100);  // the last 10 episodes, 90..99, are greedy
  q.set_q_values({1, 0, 0, 0, 0});
  Rng rng(2);
  EXPECT_GT(NonGreedyRate(q, 89, rng, 2000), 0.7);
  EXPECT_EQ(NonGreedyRate(q, 90, rng, 2000), 0.0);
  EXPECT_EQ(NonGreedyRate(q, 99, rng, 2000), 0.0);
  // UCB in the tail ignores untried actions too.
  LearnerParams u = Ucb(12.5, TieBreak::kLowestIndex);
  u.greedy_tail_fraction = 0.1;
  TabularQ ucb(1, 5, u, 100);
  ucb.set_q_values({0, 5, 0, 0, 0});
  EXPECT_EQ(ucb.Act(0, 0, rng), 0);   // exploring: untried, lowest index
  EXPECT_EQ(ucb.Act(0, 95, rng), 1);  // greedy tail
  // No tail by default.
  TabularQ none(1, 5, Epsilon(1.0, 1.0, 1.0), 100);
  none.set_q_values({1, 0, 0, 0, 0});
  EXPECT_GT(NonGreedyRate(none, 99, rng, 2000), 0.7);
}

// A table too large for the caches (32 MB or more: 2 MiB pages, prefetches) learns exactly what
// a small one does on the same states: the same actions, values and counts, bit for bit, for
// K = 3's 125 joint actions (the maximum over four running maxima, UCB's short score path).
TEST(LearnerTest, ALargeTableLearnsWhatASmallOneDoes) {
  constexpr int kActions = 125, kUsed = 64, kLarge = 70000;  // 70 MB of values
  for (const LearnerParams& base : {Ucb(12.5), Epsilon(1.0, 0.05, 0.5)}) {
    LearnerParams p = base;
    p.alpha = 0.5;
    p.gamma = 0.9;
    TabularQ small(kUsed, kActions, p, 400), large(kLarge, kActions, p, 400);
    Rng rs = Rng::Stream(7, 1, 2, 3), rl = Rng::Stream(7, 1, 2, 3), world = Rng::Stream(8, 0, 0, 0);
    int x = 0;
    for (std::int64_t step = 0; step < 60000; ++step) {
      const std::int64_t episode = step / 150;
      const int a = small.Act(x, episode, rs);
      large.PrefetchEntry(x, a);
      ASSERT_EQ(large.Act(x, episode, rl), a) << "step " << step;
      const int next = static_cast<int>(world.Below(kUsed));
      const double r = static_cast<double>(world.Below(3) == 0 ? world.Below(3) * 5 : 0);
      const bool terminal = world.Below(20) == 0;
      large.PrefetchRow(next);
      small.Update(x, a, r, next, terminal, rs);
      large.Update(x, a, r, next, terminal, rl);
      x = next;
    }
    for (int s = 0; s < kUsed; ++s) {
      ASSERT_EQ(small.MaxQ(s), large.MaxQ(s)) << "state " << s;
      for (int a = 0; a < kActions; ++a) {
        ASSERT_EQ(small.q(s, a), large.q(s, a)) << "state " << s << " action " << a;
        ASSERT_EQ(small.visits(s, a), large.visits(s, a));
      }
    }
  }
}

// MaxQ over four running maxima is the row's maximum, for every row width: with the maximum at
// each position alone, and on rows of many ties.
TEST(LearnerTest, MaxQIsTheRowMaximum) {
  Rng rng = Rng::Stream(3, 0, 0, 0);
  for (int actions : {1, 5, 7, 8, 9, 25, 125}) {
    const int rows = actions + 50;
    TabularQ q(rows, actions, LearnerParams{}, 1);
    std::vector<double> values(static_cast<std::size_t>(rows * actions), -1.0);
    for (int x = 0; x < actions; ++x) values[static_cast<std::size_t>(x * actions + x)] = 2.0;
    for (int x = actions; x < rows; ++x)
      for (int a = 0; a < actions; ++a)
        values[static_cast<std::size_t>(x * actions + a)] = static_cast<double>(rng.Below(4)) - 1.5;
    q.set_q_values(values);
    for (int x = 0; x < rows; ++x) {
      double want = values[static_cast<std::size_t>(x * actions)];
      for (int a = 1; a < actions; ++a)
        want = std::max(want, values[static_cast<std::size_t>(x * actions + a)]);
      EXPECT_EQ(q.MaxQ(x), want) << actions << " actions, row " << x;
    }
  }
}

TEST(LearnerTest, SetToRowMedian) {
  TabularQ q(2, 5, LearnerParams{}, 10);
  q.set_q_values({1, 5, 3, 2, 4, /*state 1*/ 0, 0, 0, 0, 0});
  q.SetToRowMedian(0, 1);
  EXPECT_EQ(q.q(0, 1), 3.0);
  TabularQ even(1, 4, LearnerParams{}, 10);
  even.set_q_values({1, 2, 3, 10});
  even.SetToRowMedian(0, 3);
  EXPECT_EQ(even.q(0, 3), 2.5);
}

TEST(LearnerTest, SetQValuesChecksTheSize) {
  TabularQ q(2, 5, LearnerParams{}, 10);
  EXPECT_THROW(q.set_q_values({1, 2, 3}), CheckError);
}

TEST(LearnerTest, ValidateRejectsBadParameters) {
  auto with = [](auto edit) {
    LearnerParams p;
    edit(p);
    return p;
  };
  const std::vector<LearnerParams> bad = {
      with([](LearnerParams& p) { p.alpha = 0.0; }),
      with([](LearnerParams& p) { p.alpha = 1.5; }),
      with([](LearnerParams& p) { p.gamma = 1.0; }),
      with([](LearnerParams& p) { p.ucb_c = -1.0; }),
      with([](LearnerParams& p) { p.count_init = -0.1; }),
      with([](LearnerParams& p) { p.epsilon_start = 1.1; }),
      with([](LearnerParams& p) { p.epsilon_end = -0.1; }),
      with([](LearnerParams& p) { p.epsilon_decay_fraction = 2.0; }),
      with([](LearnerParams& p) { p.epsilon_visits = -1.0; }),
      with([](LearnerParams& p) { p.epsilon_visits = std::numeric_limits<double>::infinity(); }),
      with([](LearnerParams& p) { p.greedy_tail_fraction = -0.5; }),
      with([](LearnerParams& p) { p.hysteretic_beta = 1.5; }),
      with([](LearnerParams& p) { p.lenient_k = -1.0; }),
      with([](LearnerParams& p) { p.lenient_decay = 1.5; }),
      with([](LearnerParams& p) { p.stuck_steps = -1; }),
  };
  for (std::size_t i = 0; i < bad.size(); ++i) {
    EXPECT_THROW(Validate(bad[i]), InputError) << i;
    EXPECT_THROW(TabularQ(1, 5, bad[i], 10), InputError) << i;
  }
  EXPECT_NO_THROW(Validate(LearnerParams{}));
}

// A table larger than the machine is refused before anything is allocated, with its sizes:
// a centralized table of four agents on 8 x 8 (16.7 M joint states x 625 joint actions, UCB:
// values, counts and 1/sqrt(N), 240000 MiB). A table that fits is built.
TEST(LearnerTest, ATableLargerThanTheMachineIsRefusedWithItsSize) {
  const LearnerParams ucb;  // exploration UCB by default: three arrays
  ASSERT_EQ(ucb.exploration, Exploration::kUcb);
  const std::size_t entries = std::size_t{16777216} * 625;
  EXPECT_EQ(TableBytes(entries, ucb), entries * 3 * sizeof(double));
  LearnerParams eps = ucb;
  eps.exploration = Exploration::kEpsilonGreedy;
  EXPECT_EQ(TableBytes(entries, eps), entries * 2 * sizeof(double));
  const std::size_t memory = PhysicalMemoryBytes();
  ASSERT_GT(memory, std::size_t{0});
  if (memory >= TableBytes(entries, ucb)) GTEST_SKIP() << "this machine has 240 GiB or more";
  try {
    TabularQ q(16777216, 625, ucb, 10);
    ADD_FAILURE() << "a table of " << (TableBytes(entries, ucb) >> 20) << " MiB was built";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("16777216 states x 625 actions needs 240000 MiB"), std::string::npos)
        << what;
    EXPECT_NE(what.find("this machine's"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(TabularQ(4096, 5, ucb, 10));
}

}  // namespace
}  // namespace saic
