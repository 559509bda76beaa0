// Tests of the wire-sample validators and the drop counter (saic/dds/validate.h): for every
// topic type a well-formed sample passes and each broken field is named with its reason; values
// at the edges of their ranges pass; hostile values (NaN and infinities, sequence lengths no
// buffer backs, unknown enums, unterminated strings) are refused with what they are; every
// reason has a sample that gets it; the batches the lockstep protocol produces over a whole
// phase (truncations, the stuck rule, idle lanes) all pass. Pure functions: no DDS entity, no
// domain. fuzz/wire_fuzz.cc feeds the same validators every value.
#include "saic/dds/validate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "saic/dds/sequence.h"
#include "saic/environment.h"
#include "saic/rng.h"
#include "saic/runner.h"

namespace saic::dds {
namespace {

static_assert(StepContext{}.actions == kNumActions, "actions on the wire are the core's");
static_assert(StepContext{}.agents == kNumAgents, "agent ids on the wire are the core's");

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A 4x4 run with 4 lanes and K = 100, in phase 2 at tick 7, read by agent 1.
StepContext Ctx() {
  StepContext c;
  c.run_id = 42;
  c.phase_index = 2;
  c.agent_id = 1;
  c.lanes = 4;
  c.cells = 16;
  c.episodes = 100;
  c.ticks = TickWindow::Exactly(7);
  return c;
}

// Expects `v` to be rejected for `r`, with every `words` in its text.
void ExpectReject(const Verdict& v, Reason r, std::initializer_list<const char*> words = {}) {
  EXPECT_FALSE(v.ok());
  EXPECT_EQ(ReasonName(v.reason), ReasonName(r)) << v.text;
  EXPECT_FALSE(v.text.empty());
  for (const char* w : words) EXPECT_NE(v.text.find(w), std::string::npos) << v.text;
}
#define EXPECT_OK(expr)              \
  do {                               \
    const Verdict v_ = (expr);       \
    EXPECT_TRUE(v_.ok()) << v_.text; \
  } while (0)

msg::ObservationLane Obs(std::uint16_t lane, std::uint16_t cell, std::uint32_t episode = 3) {
  msg::ObservationLane o{};
  o.lane = lane;
  o.cell = cell;
  o.episode = episode;
  o.step = 5;
  return o;
}

// An observation batch as the environment writes it: lane 0 current with an outcome, lane 1 a
// truncated episode's final observation then its next episode, lane 2 idle with an outcome,
// lane 3 current.
struct ObsBatch {
  std::vector<msg::ObservationLane> lanes;
  msg::ObservationBatch b{};
  ObsBatch() {
    lanes.push_back(Obs(0, 1));
    lanes[0].pending = true;
    lanes[0].reward = 1.0;
    lanes[0].terminated = true;
    lanes.push_back(Obs(1, 16));
    lanes[1].final_observation = true;
    lanes.push_back(Obs(1, 4, 9));
    lanes[2].pending = true;
    lanes[2].truncated = true;
    msg::ObservationLane idle{};
    idle.lane = 2;
    idle.idle = true;
    idle.pending = true;
    idle.stuck = true;
    lanes.push_back(idle);
    lanes.push_back(Obs(3, 7));
    b.run_id = 42;
    b.agent_id = 1;
    b.phase_index = 2;
    b.tick = 7;
  }
  const msg::ObservationBatch& get() {
    Borrow(b.lanes, lanes);
    return b;
  }
};

TEST(Reasons, NamesAreDistinct) {
  std::set<std::string_view> names;
  for (int i = 0; i < kNumReasons; ++i) {
    const std::string_view n = ReasonName(static_cast<Reason>(i));
    EXPECT_FALSE(n.empty());
    EXPECT_NE(n, "unknown");
    names.insert(n);
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(kNumReasons));
  EXPECT_EQ(ReasonName(Reason::kOk), "ok");
  EXPECT_EQ(ReasonName(Reason::kWrongRun), "wrong_run");
}

TEST(TickWindowTest, Bounds) {
  EXPECT_EQ(TickWindow::Exactly(5).first, 5u);
  EXPECT_EQ(TickWindow::Exactly(5).last, 5u);
  EXPECT_EQ(TickWindow::From(5, 64).last, 69u);
  const std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  EXPECT_EQ(TickWindow::From(max - 1, 64).last, max);  // saturates
  EXPECT_EQ(TickWindow::Any().first, 0u);
  EXPECT_EQ(TickWindow::Any().last, max);
}

TEST(ObservationsTest, AcceptsWhatTheEnvironmentWrites) {
  ObsBatch ob;
  EXPECT_OK(ValidateObservations(ob.get(), Ctx()));
  StepContext any = Ctx();
  any.agent_id = 0;  // the coordinator reads both agents' batches
  ob.b.agent_id = 2;
  EXPECT_OK(ValidateObservations(ob.get(), any));
  ob.b.agent_id = 1;
  ob.lanes.clear();  // an empty batch is well formed
  EXPECT_OK(ValidateObservations(ob.get(), Ctx()));
}

TEST(ObservationsTest, RejectsTheWrongRunPhaseAgentOrTick) {
  {
    ObsBatch ob;
    ob.b.run_id = 41;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kWrongRun, {"41", "42"});
  }
  {
    ObsBatch ob;
    ob.b.phase_index = 1;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kWrongPhase, {"phase 1"});
  }
  {
    ObsBatch ob;
    ob.b.agent_id = 2;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kWrongAgent, {"agent 2"});
    StepContext any = Ctx();
    any.agent_id = 0;
    for (int id : {0, 3, 65535}) {
      ob.b.agent_id = static_cast<std::uint16_t>(id);
      ExpectReject(ValidateObservations(ob.get(), any), Reason::kWrongAgent, {"1..2"});
    }
  }
  {
    ObsBatch ob;
    ob.b.tick = 6;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kStale, {"tick 6"});
    ob.b.tick = 8;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kFuture, {"tick 8"});
    StepContext ahead = Ctx();
    ahead.ticks = TickWindow::From(7, 64);
    EXPECT_OK(ValidateObservations(ob.get(), ahead));
    ob.b.tick = 72;
    ExpectReject(ValidateObservations(ob.get(), ahead), Reason::kFuture);
  }
}

TEST(ObservationsTest, RejectsSequencesLongerThanTheirBounds) {
  ObsBatch ob;
  ob.lanes.resize(9, Obs(3, 1));  // 4 lanes hold at most 8 entries
  ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kTooLong, {"9", "8"});
  // A length over the IDL bound is refused before any entry is read: the buffer is short.
  ObsBatch big;
  StepContext wide = Ctx();
  wide.lanes = msg::kMaxLanes;
  msg::ObservationBatch b = big.get();
  b.lanes._length = msg::kMaxLaneEntries + 1;
  ExpectReject(ValidateObservations(b, wide), Reason::kTooLong, {"8193", "8192"});
  b.lanes._length = 3;
  b.lanes._buffer = nullptr;
  ExpectReject(ValidateObservations(b, wide), Reason::kBadValue, {"buffer"});
  // The span form applies the same bound.
  std::vector<msg::ObservationLane> many(9, Obs(0, 1));
  ExpectReject(ValidateObservationLanes(many, Ctx()), Reason::kTooLong);
}

TEST(ObservationsTest, RejectsLanesAndCellsOutOfRange) {
  {
    ObsBatch ob;
    ob.lanes.back().lane = 4;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kLaneOutOfRange,
                 {"lane 4", "0..3"});
  }
  for (int cell : {0, 17, 65535}) {
    ObsBatch ob;
    ob.lanes[0].cell = static_cast<std::uint16_t>(cell);
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kCellOutOfRange, {"1..16"});
  }
  {
    ObsBatch ob;  // an idle entry carries no cell
    EXPECT_EQ(ob.lanes[3].cell, 0);
    EXPECT_OK(ValidateObservations(ob.get(), Ctx()));
  }
  {
    ObsBatch ob;
    ob.lanes[0].episode = 100;  // K = 100: episodes 0..99
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kBadValue,
                 {"episode 100", "0..99"});
    StepContext unchecked = Ctx();
    unchecked.episodes = 0;
    EXPECT_OK(ValidateObservations(ob.get(), unchecked));
  }
}

TEST(ObservationsTest, RejectsBadRewardsAndFlags) {
  for (double r : {kNaN, kInf, -kInf}) {
    ObsBatch ob;
    ob.lanes[0].reward = r;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kBadValue, {"reward"});
  }
  auto reject = [](auto edit, const char* word) {
    ObsBatch ob;
    edit(ob.lanes);
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kBadValue, {word});
  };
  using L = std::vector<msg::ObservationLane>;
  reject([](L& l) { l[4].terminated = true; }, "without pending");
  reject([](L& l) { l[4].stuck = true; }, "without pending");
  reject([](L& l) { l[3].final_observation = true; }, "idle and a final");
  reject([](L& l) { l[3].pending = false, l[3].stuck = false; }, "idle without");
  reject([](L& l) { l[1].pending = true; }, "final observation carries");
  reject([](L& l) { l[0].truncated = true; }, "more than one");
}

TEST(ObservationsTest, RejectsLanesOutOfOrderOrRepeated) {
  {
    ObsBatch ob;
    std::swap(ob.lanes[0], ob.lanes[4]);
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kOutOfOrder, {"after lane 3"});
  }
  {
    ObsBatch ob;  // lane 1's next entry twice
    ob.lanes.insert(ob.lanes.begin() + 2, ob.lanes[2]);
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kDuplicate, {"lane 1"});
  }
  {
    ObsBatch ob;  // two final observations of one lane
    ob.lanes[2] = ob.lanes[1];
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kDuplicate);
  }
  {
    ObsBatch ob;  // a current entry before the final one
    std::swap(ob.lanes[1], ob.lanes[2]);
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kDuplicate);
  }
  {
    ObsBatch ob;  // final observation, then idle (the lane has no next episode): fine
    ob.lanes[2] = ob.lanes[3];
    ob.lanes[2].lane = 1;
    ob.lanes[2].stuck = false;
    ob.lanes[2].truncated = true;
    EXPECT_OK(ValidateObservations(ob.get(), Ctx()));
  }
}

TEST(ObservationsTest, AFinalObservationTravelsWithItsTruncatedOutcome) {
  {
    ObsBatch ob;  // the outcome after the final observation is not "truncated"
    ob.lanes[2].truncated = false;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kBadValue,
                 {"entry 1 (lane 1)", "final observation without"});
  }
  {
    ObsBatch ob;  // a final observation as the batch's last entry
    ob.lanes.pop_back();
    ob.lanes.back() = ob.lanes[1];
    ob.lanes.back().lane = 3;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kBadValue,
                 {"lane 3", "final observation without"});
  }
  {
    ObsBatch ob;  // a truncated outcome with no final observation before it
    ob.lanes[4].pending = true;
    ob.lanes[4].truncated = true;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kBadValue,
                 {"entry 4 (lane 3)", "truncated outcome without"});
  }
  {
    ObsBatch ob;  // the outcome is on another lane than the final observation
    ob.lanes.erase(ob.lanes.begin() + 3);
    ob.lanes[2].lane = 2;
    ExpectReject(ValidateObservations(ob.get(), Ctx()), Reason::kBadValue,
                 {"entry 1 (lane 1)", "final observation without"});
  }
}

// --- codes and deliveries -----------------------------------------------------------------------

msg::CodeLane Code(std::uint16_t lane, std::uint16_t code, std::uint8_t bits = 2) {
  msg::CodeLane c{};
  c.lane = lane;
  c.code = code;
  c.bits = bits;
  c.episode = 3;
  return c;
}

struct CodeBatchOf {
  std::vector<msg::CodeLane> lanes{Code(0, 3), Code(1, 0), Code(1, 1), Code(3, 2)};
  msg::CodeBatch b{};
  CodeBatchOf() {
    lanes[1].final_observation = true;
    b.run_id = 42;
    b.agent_id = 1;
    b.phase_index = 2;
    b.tick = 7;
  }
  const msg::CodeBatch& get() {
    Borrow(b.lanes, lanes);
    return b;
  }
};

TEST(CodesTest, AcceptsAndChecksEveryField) {
  StepContext ch = Ctx();  // the channel: any agent, any tick
  ch.agent_id = 0;
  ch.ticks = TickWindow::Any();
  CodeBatchOf cb;
  EXPECT_OK(ValidateCodes(cb.get(), ch));
  cb.b.agent_id = 3;
  ExpectReject(ValidateCodes(cb.get(), ch), Reason::kWrongAgent);
  cb.b.agent_id = 2;
  EXPECT_OK(ValidateCodes(cb.get(), ch));
  cb.b.run_id = 1;
  ExpectReject(ValidateCodes(cb.get(), ch), Reason::kWrongRun);
  cb.b.run_id = 42;
  cb.b.phase_index = 3;
  ExpectReject(ValidateCodes(cb.get(), ch), Reason::kWrongPhase);
  cb.b.phase_index = 2;

  auto reject = [&](auto edit, Reason r, std::initializer_list<const char*> words = {}) {
    CodeBatchOf c;
    edit(c.lanes);
    ExpectReject(ValidateCodes(c.get(), ch), r, words);
  };
  using L = std::vector<msg::CodeLane>;
  reject([](L& l) { l[0].code = 4; }, Reason::kCodeOutOfRange, {"code 4", "2 bits"});
  reject([](L& l) { l[0].bits = 17, l[0].code = 0; }, Reason::kCodeOutOfRange, {"17", "16"});
  reject([](L& l) { l[0].bits = 0, l[0].code = 1; }, Reason::kCodeOutOfRange);
  reject([](L& l) { l[3].lane = 4; }, Reason::kLaneOutOfRange);
  reject([](L& l) { l[3].lane = 0; }, Reason::kOutOfOrder);
  reject([](L& l) { l[1].final_observation = false; }, Reason::kDuplicate);
  reject([](L& l) { l[0].episode = 1000; }, Reason::kBadValue, {"episode"});
  reject([](L& l) { l.resize(9, Code(3, 0)); }, Reason::kTooLong);
  {
    CodeBatchOf c;  // no communication: B = 0, every code 0
    for (auto& l : c.lanes) l.bits = 0, l.code = 0;
    EXPECT_OK(ValidateCodes(c.get(), ch));
    c.lanes[2].bits = 16;  // the widest code
    c.lanes[2].code = 65535;
    EXPECT_OK(ValidateCodes(c.get(), ch));
  }
}

msg::DeliveredLane Delivery(std::uint16_t lane, std::uint16_t code, std::uint8_t bits = 2) {
  msg::DeliveredLane d{};
  d.lane = lane;
  d.code = code;
  d.bits = bits;
  d.episode = 3;
  d.step = 5;
  return d;
}

struct DeliveredBatchOf {
  std::vector<msg::DeliveredLane> lanes{Delivery(0, 3), Delivery(1, 0), Delivery(2, 1),
                                        Delivery(3, 2)};
  msg::DeliveredBatch b{};
  DeliveredBatchOf() {
    lanes[1].erased = true;
    lanes[2].flipped = 1;
    b.run_id = 42;
    b.agent_id = 1;
    b.sender_id = 2;
    b.phase_index = 2;
    b.tick = 7;
    b.budget = 2;
  }
  const msg::DeliveredBatch& get() {
    Borrow(b.lanes, lanes);
    return b;
  }
};

TEST(DeliveredTest, AcceptsAndChecksEveryField) {
  DeliveredBatchOf db;
  EXPECT_OK(ValidateDelivered(db.get(), Ctx()));
  db.b.sender_id = 1;
  ExpectReject(ValidateDelivered(db.get(), Ctx()), Reason::kWrongAgent, {"receiver"});
  db.b.sender_id = 3;
  ExpectReject(ValidateDelivered(db.get(), Ctx()), Reason::kWrongAgent, {"sender 3"});
  db.b.sender_id = 2;
  db.b.agent_id = 2;
  ExpectReject(ValidateDelivered(db.get(), Ctx()), Reason::kWrongAgent, {"agent 2"});
  db.b.agent_id = 1;
  db.b.budget = 31;
  ExpectReject(ValidateDelivered(db.get(), Ctx()), Reason::kBudgetOutOfRange, {"31", "0..30"});
  db.b.budget = 1;  // 2-bit codes under a 1-bit budget: the channel would have cut them
  ExpectReject(ValidateDelivered(db.get(), Ctx()), Reason::kCodeOutOfRange, {"at most 1"});
  db.b.budget = 30;
  EXPECT_OK(ValidateDelivered(db.get(), Ctx()));
  db.b.tick = 8;
  ExpectReject(ValidateDelivered(db.get(), Ctx()), Reason::kFuture);

  auto reject = [](auto edit, Reason r, std::initializer_list<const char*> words = {}) {
    DeliveredBatchOf d;
    edit(d.lanes);
    ExpectReject(ValidateDelivered(d.get(), Ctx()), r, words);
  };
  using L = std::vector<msg::DeliveredLane>;
  reject([](L& l) { l[0].code = 7; }, Reason::kCodeOutOfRange);
  reject([](L& l) { l[2].flipped = 3; }, Reason::kBadValue, {"3 bits flipped of 2"});
  reject([](L& l) { l[1].code = 2; }, Reason::kBadValue, {"erased"});
  reject([](L& l) { l[1].flipped = 1; }, Reason::kBadValue, {"erased"});
  reject([](L& l) { l[3].lane = 9; }, Reason::kLaneOutOfRange);
  reject([](L& l) { l[3].lane = 2; }, Reason::kDuplicate);
  reject([](L& l) { std::swap(l[0], l[3]); }, Reason::kOutOfOrder);
  reject([](L& l) { l[0].episode = 100; }, Reason::kBadValue);
  ExpectReject(ValidateDeliveredLanes(std::vector<msg::DeliveredLane>(9), 2, Ctx()),
               Reason::kTooLong);
}

// --- actions and step results -------------------------------------------------------------------

msg::ActionLane Act(std::uint16_t lane, std::uint8_t action, std::uint32_t episode = 3) {
  return {episode, 5, lane, action};
}

struct ActionBatchOf {
  std::vector<msg::ActionLane> lanes{Act(0, 0), Act(1, 4), Act(3, 2)};
  msg::ActionBatch b{};
  ActionBatchOf() {
    b.run_id = 42;
    b.agent_id = 2;
    b.phase_index = 2;
    b.tick = 7;
  }
  const msg::ActionBatch& get() {
    Borrow(b.lanes, lanes);
    return b;
  }
};

TEST(ActionsTest, AcceptsAndChecksEveryField) {
  StepContext env = Ctx();  // the environment reads every agent's actions
  env.agent_id = 0;
  ActionBatchOf ab;
  EXPECT_OK(ValidateActions(ab.get(), env));
  ab.b.tick = 6;
  ExpectReject(ValidateActions(ab.get(), env), Reason::kStale);
  ab.b.tick = 7;
  ab.b.agent_id = 0;
  ExpectReject(ValidateActions(ab.get(), env), Reason::kWrongAgent);

  auto reject = [&](auto edit, Reason r, std::initializer_list<const char*> words = {}) {
    ActionBatchOf a;
    edit(a.lanes);
    ExpectReject(ValidateActions(a.get(), env), r, words);
  };
  using L = std::vector<msg::ActionLane>;
  reject([](L& l) { l[1].action = 5; }, Reason::kActionOutOfRange, {"action 5", "0..4"});
  reject([](L& l) { l[1].action = 255; }, Reason::kActionOutOfRange);
  reject([](L& l) { l[2].lane = 1; }, Reason::kDuplicate, {"twice"});
  reject([](L& l) { l[2].lane = 0; }, Reason::kOutOfOrder);
  reject([](L& l) { l[2].lane = 4; }, Reason::kLaneOutOfRange);
  reject([](L& l) { l[0].episode = 100; }, Reason::kBadValue);
  reject(
      [](L& l) {
        l = {Act(0, 0), Act(1, 0), Act(2, 0), Act(3, 0), Act(3, 0)};
      },
      Reason::kTooLong, {"5 lane entries", "at most 4"});
  ExpectReject(ValidateActionLanes(std::vector<msg::ActionLane>(5), env), Reason::kTooLong);
}

TEST(StepResultsTest, AcceptsAndChecksEveryField) {
  StepContext ctx = Ctx();
  ctx.ticks = TickWindow::Any();
  std::vector<msg::StepResultLane> lanes(2);
  lanes[0].lane = 0;
  lanes[0].reward = 10.0;
  lanes[0].episode_return = 7.29;
  lanes[0].terminated = lanes[0].done = true;
  lanes[1].lane = 2;
  msg::StepResultBatch b{};
  b.run_id = 42;
  b.phase_index = 2;
  b.tick = 1000;
  b.episodes_finished = 100;
  Borrow(b.lanes, lanes);
  EXPECT_OK(ValidateStepResults(b, ctx));
  b.episodes_finished = 101;
  ExpectReject(ValidateStepResults(b, ctx), Reason::kBadValue, {"101"});
  b.episodes_finished = 100;
  lanes[1].done = true;
  ExpectReject(ValidateStepResults(b, ctx), Reason::kBadValue, {"done"});
  lanes[1].stuck = true;
  EXPECT_OK(ValidateStepResults(b, ctx));
  lanes[0].episode_return = kNaN;
  ExpectReject(ValidateStepResults(b, ctx), Reason::kBadValue, {"finite"});
  lanes[0].episode_return = 1.0;
  lanes[1].lane = 0;
  ExpectReject(ValidateStepResults(b, ctx), Reason::kDuplicate);
  lanes[1].lane = 4;
  ExpectReject(ValidateStepResults(b, ctx), Reason::kLaneOutOfRange);
  lanes[1].lane = 1;
  b.run_id = 7;
  ExpectReject(ValidateStepResults(b, ctx), Reason::kWrongRun);
  b.run_id = 42;
  lanes.resize(5);
  Borrow(b.lanes, lanes);
  ExpectReject(ValidateStepResults(b, ctx), Reason::kTooLong);
}

// --- cross checks -------------------------------------------------------------------------------

TEST(CrossChecksTest, JointObservationsDifferOnlyInCells) {
  ObsBatch a, b;
  for (auto& o : b.lanes)
    if (!o.idle) o.cell = static_cast<std::uint16_t>(17 - o.cell);
  EXPECT_OK(ValidateJointObservations(a.lanes, b.lanes));
  b.lanes[2].step = 6;
  ExpectReject(ValidateJointObservations(a.lanes, b.lanes), Reason::kMismatch, {"step 5/6"});
  b.lanes[2].step = 5;
  b.lanes[0].reward = 0.5;
  ExpectReject(ValidateJointObservations(a.lanes, b.lanes), Reason::kMismatch);
  b.lanes[0].reward = 1.0;
  b.lanes.pop_back();
  ExpectReject(ValidateJointObservations(a.lanes, b.lanes), Reason::kMismatch, {"5 and 4"});
}

TEST(CrossChecksTest, DeliveriesMatchTheObservations) {
  ObsBatch own;  // non-idle entries: lanes 0, 1 (final), 1, 3
  std::vector<msg::DeliveredLane> d{Delivery(0, 0), Delivery(1, 0), Delivery(1, 0), Delivery(3, 0)};
  d[1].final_observation = true;
  d[2].episode = 9;
  EXPECT_OK(ValidateDeliveredMatch(own.lanes, d));
  d[2].episode = 3;
  ExpectReject(ValidateDeliveredMatch(own.lanes, d), Reason::kMismatch, {"episode 3", "episode 9"});
  d[2].episode = 9;
  d.pop_back();
  ExpectReject(ValidateDeliveredMatch(own.lanes, d), Reason::kMismatch, {"lane 3 has no code"});
  d.push_back(Delivery(3, 0));
  d.push_back(Delivery(3, 0));
  ExpectReject(ValidateDeliveredMatch(own.lanes, d), Reason::kMismatch, {"5 partner codes for 4"});
  EXPECT_OK(ValidateDeliveredMatch({}, {}));
}

TEST(CrossChecksTest, ActionsMatchTheObservations) {
  ObsBatch obs;  // lanes that act: 0, 1 (its next episode), 3
  std::vector<msg::ActionLane> a{Act(0, 0), Act(1, 0, 9), Act(3, 0)};
  EXPECT_OK(ValidateActionsMatch(obs.lanes, a));
  a[1].episode = 3;  // for the truncated episode's final observation: no action is due there
  ExpectReject(ValidateActionsMatch(obs.lanes, a), Reason::kMismatch, {"lane 1"});
  a[1].episode = 9;
  a.insert(a.begin() + 2, Act(2, 0));  // lane 2 is idle
  ExpectReject(ValidateActionsMatch(obs.lanes, a), Reason::kMismatch);
  a.erase(a.begin() + 2);
  a.pop_back();
  ExpectReject(ValidateActionsMatch(obs.lanes, a), Reason::kMismatch, {"no action for lane 3"});
}

// --- control and monitoring ---------------------------------------------------------------------

template <class E>
void SetRaw(E& e, int v) {
  static_assert(sizeof(E) == sizeof(int));
  std::memcpy(&e, &v, sizeof v);
}

TEST(PhaseControlTest, AcceptsAndChecksEveryField) {
  msg::PhaseControl c{};
  c.run_id = 42;
  c.phase_index = 3;
  c.kind = saic_msg_PHASE_DECENTRALIZED;
  c.scheme = saic_msg_SCHEME_PAC;
  c.bits = 1;
  c.episodes = 200000;
  c.lanes = 64;
  std::strcpy(c.config, "best");
  PhaseControlContext first;  // nothing followed yet
  EXPECT_OK(ValidatePhaseControl(c, first));
  PhaseControlContext ctx;
  ctx.run_id = 42;
  ctx.have_phase = true;
  ctx.last_phase = 2;
  EXPECT_OK(ValidatePhaseControl(c, ctx));
  ctx.last_phase = 3;
  ExpectReject(ValidatePhaseControl(c, ctx), Reason::kStale, {"phase 3"});
  ctx.last_phase = 2;

  auto reject = [&](auto edit, Reason r, std::initializer_list<const char*> words = {}) {
    msg::PhaseControl x = c;
    edit(x);
    ExpectReject(ValidatePhaseControl(x, ctx), r, words);
  };
  using P = msg::PhaseControl;
  reject([](P& x) { x.run_id = 0; }, Reason::kWrongRun, {"run 0"});
  reject([](P& x) { x.run_id = 43; }, Reason::kWrongRun);
  reject([](P& x) { SetRaw(x.kind, 6); }, Reason::kBadValue, {"kind 6"});
  reject([](P& x) { SetRaw(x.kind, -1); }, Reason::kBadValue);
  reject([](P& x) { SetRaw(x.scheme, 6); }, Reason::kBadValue, {"scheme 6"});
  reject([](P& x) { std::memset(x.config, 'a', sizeof x.config); }, Reason::kBadValue, {"config"});
  reject([](P& x) { x.episodes = 0; }, Reason::kBadValue, {"episodes 0"});
  reject([](P& x) { x.episodes = std::numeric_limits<std::uint64_t>::max(); }, Reason::kBadValue);
  reject([](P& x) { x.lanes = 0; }, Reason::kLaneOutOfRange);
  reject([](P& x) { x.lanes = 4097; }, Reason::kLaneOutOfRange, {"1..4096"});
  reject([](P& x) { x.bits = 17; }, Reason::kCodeOutOfRange);
  // Widths per sender: one per agent of the team, `bits` their largest.
  std::vector<std::uint8_t> widths = {1, 0, 1};
  P uneven = c;
  Borrow(uneven.widths, widths);
  EXPECT_OK(ValidatePhaseControl(uneven, ctx));  // (a team of any size)
  ctx.agents = 3;
  EXPECT_OK(ValidatePhaseControl(uneven, ctx));
  ctx.agents = 2;
  ExpectReject(ValidatePhaseControl(uneven, ctx), Reason::kBadValue, {"3 widths", "team of 2"});
  ctx.agents = 3;
  widths = {1, 0, 2};  // the largest is not bits
  ExpectReject(ValidatePhaseControl(uneven, ctx), Reason::kCodeOutOfRange, {"largest"});
  widths = {1};
  Borrow(uneven.widths, widths);
  ExpectReject(ValidatePhaseControl(uneven, {}), Reason::kBadValue, {"1 widths"});
  widths = {1, 1, 1, 1, 1};
  Borrow(uneven.widths, widths);
  ExpectReject(ValidatePhaseControl(uneven, {}), Reason::kBadValue, {"5 widths"});
  ctx.agents = 0;
  msg::PhaseControl done{};  // PHASE_DONE needs no episodes or lanes
  done.run_id = 42;
  done.phase_index = 9;
  done.kind = saic_msg_PHASE_DONE;
  EXPECT_OK(ValidatePhaseControl(done, ctx));
}

TEST(CodebookTest, AcceptsAndChecksEveryField) {
  std::vector<std::uint16_t> codes(16, 1);
  codes[21 % 16] = 0;
  msg::Codebook m{};
  m.run_id = 42;
  m.agent_id = 2;
  m.scheme = saic_msg_SCHEME_SAIC;
  m.bits = 1;
  m.version = 2;
  m.grid = 4;
  m.goal = 6;
  CodebookContext ctx;
  ctx.run_id = 42;
  ctx.agent_id = 2;
  ctx.scheme = saic_msg_SCHEME_SAIC;
  ctx.bits = 1;
  ctx.held_version = [](msg::Scheme, int) { return 1u; };
  ctx.grid = 4;
  ctx.goal = 6;
  auto check = [&](auto edit) {
    msg::Codebook x = m;
    std::vector<std::uint16_t> c = codes;
    edit(x, c);
    Borrow(x.codes, c);
    return ValidateCodebook(x, ctx);
  };
  using C = std::vector<std::uint16_t>;
  const auto none = [](msg::Codebook&, C&) {};
  EXPECT_OK(check(none));
  ExpectReject(check([](msg::Codebook& x, C&) { x.run_id = 1; }), Reason::kWrongRun);
  ExpectReject(check([](msg::Codebook& x, C&) { x.agent_id = 1; }), Reason::kWrongAgent);
  ExpectReject(check([](msg::Codebook& x, C&) { x.scheme = saic_msg_SCHEME_PAC; }),
               Reason::kWrongPhase);
  ExpectReject(check([](msg::Codebook& x, C&) { SetRaw(x.scheme, 99); }), Reason::kWrongPhase,
               {"99"});
  ExpectReject(check([](msg::Codebook& x, C&) { x.bits = 2; }), Reason::kWrongPhase);
  ExpectReject(check([](msg::Codebook& x, C&) { x.version = 1; }), Reason::kStale, {"version 1"});
  ExpectReject(check([](msg::Codebook& x, C&) { x.grid = 8; }), Reason::kBadValue, {"8x8"});
  ExpectReject(check([](msg::Codebook& x, C&) { x.goal = 7; }), Reason::kBadValue, {"goal 7"});
  ExpectReject(check([](msg::Codebook&, C& c) { c.pop_back(); }), Reason::kBadValue, {"15 codes"});
  ExpectReject(check([](msg::Codebook&, C& c) { c.push_back(0); }), Reason::kTooLong, {"17 codes"});
  ExpectReject(check([](msg::Codebook&, C& c) { c[15] = 2; }), Reason::kCodeOutOfRange,
               {"cell 16", "code 2"});
  ExpectReject(check([](msg::Codebook& x, C&) { x.run_id = 0; }), Reason::kWrongRun, {"run 0"});
  ctx.bits = 17;  // B beyond what any codebook can have
  ExpectReject(check([](msg::Codebook& x, C&) { x.bits = 17; }), Reason::kCodeOutOfRange);
}

// An agent keeps every width of a rate set as it comes (the coordinator may publish them all
// before their phases): any known scheme and B, each instance with its own version.
TEST(CodebookTest, EveryWidthOfARateSetWithItsOwnVersion) {
  CodebookContext ctx;  // scheme and B unset
  ctx.run_id = 42;
  ctx.agent_id = 1;
  ctx.grid = 4;
  ctx.goal = 6;
  std::map<std::pair<int, int>, std::uint32_t> held = {{{saic_msg_SCHEME_SAIC, 1}, 3}};
  std::vector<std::pair<int, int>> asked;
  ctx.held_version = [&](msg::Scheme s, int bits) {
    asked.emplace_back(static_cast<int>(s), bits);
    auto it = held.find({static_cast<int>(s), bits});
    return it == held.end() ? 0u : it->second;
  };
  auto book = [](msg::Scheme scheme, int bits, std::uint32_t version,
                 std::vector<std::uint16_t>& c) {
    msg::Codebook m{};
    m.run_id = 42;
    m.agent_id = 1;
    m.scheme = scheme;
    m.bits = static_cast<std::uint8_t>(bits);
    m.version = version;
    m.grid = 4;
    m.goal = 6;
    c.assign(16, static_cast<std::uint16_t>((1u << bits) - 1));
    Borrow(m.codes, c);
    return m;
  };
  std::vector<std::uint16_t> c;
  EXPECT_OK(ValidateCodebook(book(saic_msg_SCHEME_SAIC, 2, 1, c), ctx));  // B = 2: none held
  EXPECT_OK(ValidateCodebook(book(saic_msg_SCHEME_SAIC, 3, 1, c), ctx));
  EXPECT_OK(ValidateCodebook(book(saic_msg_SCHEME_PAC, 1, 1, c), ctx));   // another scheme
  EXPECT_OK(ValidateCodebook(book(saic_msg_SCHEME_SAIC, 1, 4, c), ctx));  // newer than held 3
  ExpectReject(ValidateCodebook(book(saic_msg_SCHEME_SAIC, 1, 3, c), ctx), Reason::kStale,
               {"version 3 is not after 3"});
  EXPECT_EQ(asked.back(), std::make_pair(static_cast<int>(saic_msg_SCHEME_SAIC), 1));
  ExpectReject(ValidateCodebook(book(saic_msg_SCHEME_SAIC, 2, 0, c), ctx), Reason::kStale);
  // Only valid schemes and widths are asked about.
  asked.clear();
  msg::Codebook bad = book(saic_msg_SCHEME_SAIC, 1, 9, c);
  SetRaw(bad.scheme, 6);
  ExpectReject(ValidateCodebook(bad, ctx), Reason::kBadValue, {"scheme 6 is unknown"});
  bad = book(saic_msg_SCHEME_SAIC, 1, 9, c);
  bad.bits = 17;
  ExpectReject(ValidateCodebook(bad, ctx), Reason::kCodeOutOfRange, {"bits 17"});
  EXPECT_TRUE(asked.empty());
  // One field fixed, the other free.
  ctx.bits = 2;
  EXPECT_OK(ValidateCodebook(book(saic_msg_SCHEME_CIC, 2, 1, c), ctx));
  ExpectReject(ValidateCodebook(book(saic_msg_SCHEME_SAIC, 3, 1, c), ctx), Reason::kWrongPhase,
               {"B = 3", "any B = 2"});
}

// saic-ctl, without the run's config: any run but 0, any grid the core allows, the goal on it.
TEST(CodebookTest, AWatcherTakesAnyRunAndGrid) {
  CodebookContext ctx;
  ctx.agent_id = 2;
  std::vector<std::uint16_t> codes(64, 0);
  msg::Codebook m{};
  m.run_id = 7;
  m.agent_id = 2;
  m.scheme = saic_msg_SCHEME_PAC;
  m.bits = 1;
  m.version = 1;
  m.grid = 8;
  m.goal = 22;
  Borrow(m.codes, codes);
  EXPECT_OK(ValidateCodebook(m, ctx));
  for (auto [grid, goal] : {std::pair{1, 1}, {65, 1}, {8, 0}, {8, 65}}) {
    msg::Codebook x = m;
    x.grid = static_cast<std::uint16_t>(grid);
    x.goal = static_cast<std::uint16_t>(goal);
    ExpectReject(ValidateCodebook(x, ctx), Reason::kBadValue, {"grid with goal"});
  }
  msg::Codebook x = m;
  x.grid = 4;  // 16 cells, 64 codes
  x.goal = 6;
  ExpectReject(ValidateCodebook(x, ctx), Reason::kTooLong, {"64 codes for 16 cells"});
  x = m;
  x.run_id = 0;
  ExpectReject(ValidateCodebook(x, ctx), Reason::kWrongRun, {"run 0"});
}

// Budgets per sender (saic-ctl channel set --agent I): none, or one per agent of the run, each
// in range, and the one budget their smallest; a delivery names its sender's as its budget.
TEST(DeliveredTest, BudgetsPerSender) {
  DeliveredBatchOf db;
  StepContext three = Ctx();
  three.agents = 3;
  std::vector<std::uint16_t> budgets{1, 2, 1};  // sender 2 (this batch's) at 2 bits
  Borrow(db.b.sender_budgets, budgets);
  EXPECT_OK(ValidateDelivered(db.get(), three));
  ExpectReject(ValidateDelivered(db.get(), Ctx()), Reason::kTooLong, {"3 budgets per sender"});
  budgets = {1, 1, 2};  // sender 2's is 1, the batch says 2
  Borrow(db.b.sender_budgets, budgets);
  ExpectReject(ValidateDelivered(db.get(), three), Reason::kBadValue, {"sender 2"});
  budgets = {31, 2, 2};
  Borrow(db.b.sender_budgets, budgets);
  ExpectReject(ValidateDelivered(db.get(), three), Reason::kBudgetOutOfRange, {"agent 1"});
  db.b.sender_budgets._buffer = nullptr;  // a length without elements
  ExpectReject(ValidateDelivered(db.get(), three), Reason::kBadValue);
  db.b.sender_budgets = {};
  EXPECT_OK(ValidateDelivered(db.get(), three));  // none: every sender's is the budget
}

TEST(ChannelSettingsTest, BudgetsPerSender) {
  msg::ChannelSettings s{};
  s.version = 3;
  s.budget = 1;
  std::vector<std::uint16_t> budgets{2, 1, 2};
  Borrow(s.sender_budgets, budgets);
  ChannelSettingsContext ctx;
  ctx.version = 2;
  EXPECT_OK(ValidateChannelSettings(s, ctx));  // any team
  ctx.agents = 3;
  EXPECT_OK(ValidateChannelSettings(s, ctx));
  ctx.agents = 2;
  ExpectReject(ValidateChannelSettings(s, ctx), Reason::kTooLong, {"3 budgets", "2 agents"});
  ctx.agents = 3;
  s.budget = 2;  // not their smallest
  ExpectReject(ValidateChannelSettings(s, ctx), Reason::kBadValue, {"smallest"});
  s.budget = 1;
  budgets = {2, 1, 31};
  Borrow(s.sender_budgets, budgets);
  ExpectReject(ValidateChannelSettings(s, ctx), Reason::kBudgetOutOfRange, {"agent 3"});
  budgets = {1};
  Borrow(s.sender_budgets, budgets);
  ctx.agents = 0;  // any team: 2..4
  ExpectReject(ValidateChannelSettings(s, ctx), Reason::kTooLong);
  budgets = {1, 1, 1, 1, 1};
  Borrow(s.sender_budgets, budgets);
  ExpectReject(ValidateChannelSettings(s, ctx), Reason::kTooLong);
}

TEST(ChannelStatsTest, BudgetsPerSender) {
  msg::ChannelStats s{};
  s.run_id = 42;
  s.budget = 1;
  std::vector<std::uint16_t> budgets{2, 1, 2};
  Borrow(s.sender_budgets, budgets);
  ChannelStatsContext ctx;
  EXPECT_OK(ValidateChannelStats(s, ctx));
  ctx.agents = 2;
  ExpectReject(ValidateChannelStats(s, ctx), Reason::kTooLong);
  ctx.agents = 3;
  s.budget = 2;
  ExpectReject(ValidateChannelStats(s, ctx), Reason::kBadValue, {"smallest"});
  budgets = {2, 2, 2};  // one budget, named for every sender (what the channel writes)
  Borrow(s.sender_budgets, budgets);
  EXPECT_OK(ValidateChannelStats(s, ctx));
}

TEST(ChannelSettingsTest, AcceptsAndChecksEveryField) {
  msg::ChannelSettings s{};
  s.run_id = 0;  // whatever run is current
  s.version = 3;
  s.budget = 1;
  s.erasure = 0.25;
  s.flip = 0.1;
  s.request_id = 0x5a1c;  // the setter's, echoed in ChannelStats.settings_request_id
  ChannelSettingsContext ctx;
  ctx.run_id = 42;
  ctx.version = 2;
  EXPECT_OK(ValidateChannelSettings(s, ctx));
  s.run_id = 42;
  EXPECT_OK(ValidateChannelSettings(s, ctx));
  s.run_id = 41;
  ExpectReject(ValidateChannelSettings(s, ctx), Reason::kWrongRun);
  ChannelSettingsContext before_run;  // no run yet: any run's settings are kept
  EXPECT_OK(ValidateChannelSettings(s, before_run));
  s.run_id = 0;
  s.version = 2;
  ExpectReject(ValidateChannelSettings(s, ctx), Reason::kStale);
  s.version = 3;
  s.budget = 31;
  ExpectReject(ValidateChannelSettings(s, ctx), Reason::kBudgetOutOfRange);
  s.budget = 0;
  EXPECT_OK(ValidateChannelSettings(s, ctx));
  for (double p : {kNaN, -0.1, 1.1, kInf}) {
    msg::ChannelSettings x = s;
    x.erasure = p;
    ExpectReject(ValidateChannelSettings(x, ctx), Reason::kBadValue, {"erasure"});
    x = s;
    x.flip = p;
    ExpectReject(ValidateChannelSettings(x, ctx), Reason::kBadValue, {"flip"});
  }
}

TEST(ChannelStatsTest, AcceptsAndChecksEveryField) {
  msg::ChannelStats s{};
  s.run_id = 42;
  s.budget = 2;
  s.erasure = 0.25;
  s.messages = 100;
  s.bits = 150;
  s.truncated = 10;
  s.erased = 25;
  s.flipped_bits = 15;
  s.messages_per_s = 28000.0;
  ChannelStatsContext ctx;
  EXPECT_OK(ValidateChannelStats(s, ctx));
  ctx.run_id = 41;
  ExpectReject(ValidateChannelStats(s, ctx), Reason::kWrongRun);
  ctx.run_id = 42;
  auto reject = [&](auto edit, Reason r) {
    msg::ChannelStats x = s;
    edit(x);
    ExpectReject(ValidateChannelStats(x, ctx), r);
  };
  using S = msg::ChannelStats;
  reject([](S& x) { x.budget = 40; }, Reason::kBudgetOutOfRange);
  reject([](S& x) { x.flip = kNaN; }, Reason::kBadValue);
  reject([](S& x) { x.erased = 101; }, Reason::kBadValue);
  reject([](S& x) { x.flipped_bits = 151; }, Reason::kBadValue);
  reject([](S& x) { x.bits_per_s = -1.0; }, Reason::kBadValue);
  reject([](S& x) { x.erased_per_s = kInf; }, Reason::kBadValue);
  // The request id in effect belongs to settings a setter sent, never to the defaults.
  reject([](S& x) { x.settings_request_id = 7; }, Reason::kBadValue);
  S applied = s;
  applied.settings_version = 3;
  applied.settings_request_id = 7;
  EXPECT_OK(ValidateChannelStats(applied, ctx));
}

TEST(ProcessStatusTest, AcceptsAndChecksEveryField) {
  msg::ProcessStatus s{};
  std::strcpy(s.name, "agent1");
  s.role = saic_msg_ROLE_AGENT;
  s.agent_id = 1;
  s.state = saic_msg_STATE_RUNNING;
  s.kind = saic_msg_PHASE_DECENTRALIZED;
  s.ticks_per_s = 4580.0;
  ProcessStatusContext ctx;
  EXPECT_OK(ValidateProcessStatus(s, ctx));
  auto reject = [&](auto edit, Reason r, std::initializer_list<const char*> words = {}) {
    msg::ProcessStatus x = s;
    edit(x);
    ExpectReject(ValidateProcessStatus(x, ctx), r, words);
  };
  using P = msg::ProcessStatus;
  reject([](P& x) { x.name[0] = '\0'; }, Reason::kBadValue, {"empty"});
  reject([](P& x) { std::memset(x.name, 'x', sizeof x.name); }, Reason::kBadValue, {"name"});
  reject([](P& x) { std::memset(x.detail, 'x', sizeof x.detail); }, Reason::kBadValue, {"detail"});
  reject([](P& x) { SetRaw(x.role, 5); }, Reason::kBadValue, {"role 5"});
  reject([](P& x) { SetRaw(x.state, 6); }, Reason::kBadValue, {"state 6"});
  reject([](P& x) { SetRaw(x.kind, 77); }, Reason::kBadValue, {"kind 77"});
  reject([](P& x) { x.agent_id = 0; }, Reason::kWrongAgent);
  reject([](P& x) { x.agent_id = 5; }, Reason::kWrongAgent);  // (agents 4 by default)
  ctx.agents = 2;
  reject([](P& x) { x.agent_id = 3; }, Reason::kWrongAgent);
  ctx.agents = 4;
  reject([](P& x) { x.role = saic_msg_ROLE_CHANNEL; }, Reason::kWrongAgent);  // agent_id 1
  reject([](P& x) { x.ticks_per_s = kNaN; }, Reason::kBadValue);
  reject([](P& x) { x.ticks_per_s = -1.0; }, Reason::kBadValue);
  // The width in use and the drops by reason.
  s.bits = 16;
  s.drops[static_cast<int>(Reason::kStale)] = 58;
  s.drops[kNumReasons - 1] = 3;
  EXPECT_OK(ValidateProcessStatus(s, ctx));
  reject([](P& x) { x.bits = 17; }, Reason::kCodeOutOfRange, {"bits 17"});
  reject([](P& x) { x.drops[0] = 1; }, Reason::kBadValue, {"drops[0]"});
  msg::ProcessStatus env = s;
  std::strcpy(env.name, "environment");
  env.role = saic_msg_ROLE_ENVIRONMENT;
  env.agent_id = 0;
  env.bits = 0;
  EXPECT_OK(ValidateProcessStatus(env, ctx));
  env.bits = 1;  // only an agent has a width
  ExpectReject(ValidateProcessStatus(env, ctx), Reason::kCodeOutOfRange, {"bits 1"});
}

TEST(ProgressTest, AcceptsAndChecksEveryField) {
  msg::Progress p{};
  p.run_id = 42;
  p.phase_index = 3;
  p.kind = saic_msg_PHASE_DECENTRALIZED;
  p.scheme = saic_msg_SCHEME_PAC;
  p.bits = 1;
  p.episodes = 20000;
  p.episodes_done = 1200;
  p.tick = 9000;
  p.lane_steps = 140000;
  p.window_s = 0.25;
  p.window_episodes = 80;
  p.window_mean_return = 4.3;
  p.lane_steps_per_s = 310000.0;
  ProgressContext ctx;
  EXPECT_OK(ValidateProgress(p, ctx));
  ctx.run_id = 41;
  ExpectReject(ValidateProgress(p, ctx), Reason::kWrongRun);
  ctx.run_id = 42;
  EXPECT_OK(ValidateProgress(p, ctx));
  auto reject = [&](auto edit, Reason r, std::initializer_list<const char*> words = {}) {
    msg::Progress x = p;
    edit(x);
    ExpectReject(ValidateProgress(x, ctx), r, words);
  };
  using P = msg::Progress;
  reject([](P& x) { x.run_id = 0; }, Reason::kWrongRun);
  reject([](P& x) { x.kind = saic_msg_PHASE_NONE; }, Reason::kBadValue, {"kind 0"});
  reject([](P& x) { x.kind = saic_msg_PHASE_DONE; }, Reason::kBadValue, {"kind 5"});
  reject([](P& x) { SetRaw(x.kind, -1); }, Reason::kBadValue, {"kind -1"});
  reject([](P& x) { SetRaw(x.scheme, 6); }, Reason::kBadValue, {"scheme 6"});
  reject([](P& x) { x.bits = 17; }, Reason::kCodeOutOfRange, {"bits 17"});
  reject([](P& x) { x.episodes = 0; }, Reason::kBadValue);
  reject([](P& x) { x.episodes_done = 20001; }, Reason::kBadValue, {"20001 of 20000"});
  reject([](P& x) { x.window_episodes = 1201; }, Reason::kBadValue, {"1201"});
  reject([](P& x) { x.window_s = kNaN; }, Reason::kBadValue);
  reject([](P& x) { x.window_s = -0.25; }, Reason::kBadValue);
  reject([](P& x) { x.lane_steps_per_s = kInf; }, Reason::kBadValue);
  reject([](P& x) { x.window_mean_return = kNaN; }, Reason::kBadValue, {"mean return"});
  reject([](P& x) { x.window_episodes = 0; }, Reason::kBadValue, {"of 0 episodes"});
  p.window_episodes = 0;  // a window without episodes: mean 0
  p.window_mean_return = 0.0;
  EXPECT_OK(ValidateProgress(p, ctx));
  p.episodes_done = p.episodes;  // the phase's last sample
  p.kind = saic_msg_PHASE_GREEDY_EXECUTION;
  EXPECT_OK(ValidateProgress(p, ctx));
}

TEST(ResultTest, AcceptsAndChecksEveryField) {
  msg::Result r{};
  r.run_id = 42;
  r.scheme = saic_msg_SCHEME_SAIC;
  r.bits = 2;
  r.objective = 4.5;
  r.optimum = 5.0;
  r.normalized = r.objective / r.optimum;
  r.is_run_result = true;
  ResultContext ctx;
  EXPECT_OK(ValidateResult(r, ctx));
  ctx.run_id = 41;
  ExpectReject(ValidateResult(r, ctx), Reason::kWrongRun);
  ctx.run_id = 42;
  auto reject = [&](auto edit, Reason r2, std::initializer_list<const char*> words = {}) {
    msg::Result x = r;
    edit(x);
    ExpectReject(ValidateResult(x, ctx), r2, words);
  };
  using R = msg::Result;
  reject([](R& x) { x.run_id = 0; }, Reason::kWrongRun);
  reject([](R& x) { SetRaw(x.scheme, 6); }, Reason::kBadValue, {"scheme 6"});
  reject([](R& x) { SetRaw(x.scheme, -1); }, Reason::kBadValue, {"scheme -1"});
  reject([](R& x) { x.bits = 17; }, Reason::kCodeOutOfRange, {"bits 17"});
  reject([](R& x) { x.objective = kNaN; }, Reason::kBadValue);
  reject([](R& x) { x.optimum = 0.0; }, Reason::kBadValue);
  reject([](R& x) { x.optimum = -5.0; }, Reason::kBadValue);
  reject([](R& x) { x.optimum = kInf; }, Reason::kBadValue);
  reject([](R& x) { x.normalized = 0.91; }, Reason::kBadValue, {"normalized"});
  reject([](R& x) { x.normalized = kNaN; }, Reason::kBadValue, {"normalized"});
  r.scheme = saic_msg_SCHEME_CENTRALIZED;  // a policy that does not depend on B
  r.bits = 0;
  r.objective = 5.0;
  r.normalized = 1.0;
  EXPECT_OK(ValidateResult(r, ctx));
}

// --- end-of-phase reports -----------------------------------------------------------------------

TEST(PhaseSummaryTest, AcceptsAndChecksEveryField) {
  std::vector<double> visits(2 * 16, 3.0);
  msg::PhaseSummary m{};
  m.run_id = 42;
  m.phase_index = 2;
  m.ticks = 900;
  m.lane_steps = 3000;
  m.episodes = 100;
  m.stuck_episodes = 10;
  m.truncated_episodes = 90;
  m.visit_tail_fraction = 0.15;
  m.agents = 2;
  m.cells = 16;
  PhaseSummaryContext ctx;
  ctx.run_id = 42;
  ctx.phase_index = 2;
  ctx.cells = 16;
  ctx.episodes = 100;
  auto check = [&](auto edit) {
    msg::PhaseSummary x = m;
    std::vector<double> v = visits;
    edit(x, v);
    Borrow(x.visits, v);
    return ValidatePhaseSummary(x, ctx);
  };
  using M = msg::PhaseSummary;
  using V = std::vector<double>;
  EXPECT_OK(check([](M&, V&) {}));
  EXPECT_OK(check([](M& x, V&) { x.visit_tail_fraction = 1.0; }));
  ExpectReject(check([](M& x, V&) { x.run_id = 1; }), Reason::kWrongRun);
  ExpectReject(check([](M& x, V&) { x.phase_index = 3; }), Reason::kWrongPhase);
  ExpectReject(check([](M& x, V&) { x.cells = 64; }), Reason::kBadValue, {"64 cells"});
  ExpectReject(check([](M& x, V&) { x.agents = 3; }), Reason::kBadValue, {"3 agents"});
  ExpectReject(check([](M& x, V&) { x.episodes = 99; }), Reason::kBadValue, {"K = 100"});
  ExpectReject(check([](M& x, V&) { x.truncated_episodes = 91; }), Reason::kBadValue,
               {"91 truncated"});
  ExpectReject(
      check([](M& x, V&) { x.stuck_episodes = std::numeric_limits<std::uint64_t>::max(); }),
      Reason::kBadValue);  // no wrap-around in stuck + truncated
  for (double f : {0.0, -0.1, 1.5, kNaN})
    ExpectReject(check([f](M& x, V&) { x.visit_tail_fraction = f; }), Reason::kBadValue,
                 {"visit_tail_fraction"});
  ExpectReject(check([](M&, V& v) { v.pop_back(); }), Reason::kBadValue, {"31 visits", "32"});
  ExpectReject(check([](M&, V& v) { v.push_back(0.0); }), Reason::kTooLong, {"33 visits"});
  ExpectReject(check([](M&, V& v) { v[7] = -1.0; }), Reason::kBadValue, {"visits[7]"});
  ExpectReject(check([](M&, V& v) { v[31] = kInf; }), Reason::kBadValue, {"visits[31]"});
  // An unbounded sequence: a length no buffer backs is refused before a value is read.
  double one = 0.0;
  msg::PhaseSummary huge = m;
  huge.visits = {0, std::numeric_limits<std::uint32_t>::max(), &one, false};
  ExpectReject(ValidatePhaseSummary(huge, ctx), Reason::kTooLong);
  huge.visits = {32, 32, nullptr, false};
  ExpectReject(ValidatePhaseSummary(huge, ctx), Reason::kBadValue, {"without a buffer"});
}

TEST(QTableTest, AcceptsAndChecksEveryField) {
  const std::size_t n = 16 * 2 * 5;  // 4x4 cells, 2 received codes, 5 actions
  std::vector<double> q(n, 0.5), visits(n, 7.0);
  msg::QTable t{};
  t.run_id = 42;
  t.phase_index = 3;
  t.agent_id = 2;
  t.scheme = saic_msg_SCHEME_PAC;
  t.bits = 1;
  t.num_states = 32;
  t.num_actions = 5;
  t.received_codes = 2;
  QTableContext ctx;
  ctx.run_id = 42;
  ctx.phase_index = 3;
  ctx.agent_id = 2;
  ctx.scheme = saic_msg_SCHEME_PAC;
  ctx.bits = 1;
  ctx.cells = 16;
  ctx.received_codes = 2;
  auto check = [&](auto edit) {
    msg::QTable x = t;
    std::vector<double> qq = q, vv = visits;
    edit(x, qq, vv);
    Borrow(x.q, qq);
    Borrow(x.visits, vv);
    return ValidateQTable(x, ctx);
  };
  using T = msg::QTable;
  using V = std::vector<double>;
  EXPECT_OK(check([](T&, V&, V&) {}));
  ExpectReject(check([](T& x, V&, V&) { x.run_id = 1; }), Reason::kWrongRun);
  ExpectReject(check([](T& x, V&, V&) { x.phase_index = 2; }), Reason::kWrongPhase);
  ExpectReject(check([](T& x, V&, V&) { x.agent_id = 1; }), Reason::kWrongAgent);
  ExpectReject(check([](T& x, V&, V&) { x.scheme = saic_msg_SCHEME_SAIC; }), Reason::kWrongPhase);
  ExpectReject(check([](T& x, V&, V&) { SetRaw(x.scheme, -7); }), Reason::kWrongPhase, {"-7"});
  ExpectReject(check([](T& x, V&, V&) { x.bits = 2; }), Reason::kWrongPhase);
  ExpectReject(check([](T& x, V&, V&) { x.num_actions = 25; }), Reason::kBadValue, {"25 actions"});
  ExpectReject(check([](T& x, V&, V&) { x.received_codes = 4; }), Reason::kBadValue,
               {"4 received codes"});
  ExpectReject(check([](T& x, V&, V&) { x.num_states = 33; }), Reason::kBadValue, {"33 states"});
  ExpectReject(check([](T&, V& qq, V&) { qq.pop_back(); }), Reason::kBadValue, {"159 q values"});
  ExpectReject(check([](T&, V&, V& vv) { vv.push_back(0); }), Reason::kTooLong, {"161 visit"});
  ExpectReject(check([](T&, V& qq, V&) { qq[3] = kNaN; }), Reason::kBadValue, {"q[3]"});
  ExpectReject(check([](T&, V& qq, V&) { qq[0] = -kInf; }), Reason::kBadValue, {"q[0]"});
  EXPECT_OK(check([](T&, V& qq, V&) { qq[0] = -1e300; }));  // any finite value
  ExpectReject(check([](T&, V&, V& vv) { vv[9] = -1.0; }), Reason::kBadValue, {"visits[9]"});
  ctx.received_codes = 0;  // any number of received codes, as long as the shape agrees
  EXPECT_OK(check([](T&, V&, V&) {}));
  ExpectReject(check([](T& x, V&, V&) { x.received_codes = 0, x.num_states = 0; }),
               Reason::kBadValue, {"0 received codes"});
  // Shapes whose products overflow 32 bits are compared in 64: no wrap-around to "fits".
  ExpectReject(check([](T& x, V&, V&) { x.received_codes = 65535, x.num_states = 16 * 65535; }),
               Reason::kBadValue, {"q values"});
  double one = 0.0;
  msg::QTable huge = t;
  huge.q = {0, std::numeric_limits<std::uint32_t>::max(), &one, false};
  huge.visits = {0, std::numeric_limits<std::uint32_t>::max(), &one, false};
  ctx.received_codes = 2;
  ExpectReject(ValidateQTable(huge, ctx), Reason::kTooLong);
}

// --- boundaries and hostile values --------------------------------------------------------------

TEST(BoundariesTest, ValuesAtTheEdgesOfTheirRangesPass) {
  {
    ObsBatch ob;  // the last lane, the first and the last cell, the last episode
    ob.lanes[4].lane = 3;
    ob.lanes[0].cell = 1;
    ob.lanes[4].cell = 16;
    ob.lanes[4].episode = 99;
    EXPECT_OK(ValidateObservations(ob.get(), Ctx()));
    ob.b.tick = std::numeric_limits<std::uint64_t>::max();
    StepContext any = Ctx();
    any.ticks = TickWindow::Any();
    EXPECT_OK(ValidateObservations(ob.get(), any));
    StepContext window = Ctx();
    window.ticks = TickWindow::From(7, 64);
    for (std::uint64_t t : {7u, 71u}) {
      ob.b.tick = t;
      EXPECT_OK(ValidateObservations(ob.get(), window));
    }
  }
  {
    CodeBatchOf cb;  // 2^B - 1 for every B up to 16
    StepContext ch = Ctx();
    ch.ticks = TickWindow::Any();
    for (int bits = 0; bits <= 16; ++bits) {
      cb.lanes[0].bits = static_cast<std::uint8_t>(bits);
      cb.lanes[0].code = static_cast<std::uint16_t>((1u << bits) - 1);
      SCOPED_TRACE(bits);
      EXPECT_OK(ValidateCodes(cb.get(), ch));
    }
  }
  {
    ActionBatchOf ab;  // the last action, the highest agent id
    ab.lanes[2].action = 4;
    StepContext env = Ctx();
    env.agent_id = 0;
    EXPECT_OK(ValidateActions(ab.get(), env));
  }
  {
    DeliveredBatchOf db;  // the largest budget, all bits of a code flipped
    db.b.budget = 30;
    db.lanes[2].flipped = 2;
    EXPECT_OK(ValidateDelivered(db.get(), Ctx()));
  }
}

TEST(BoundariesTest, BatchesAsLongAsTheIdlAllows) {
  StepContext wide = Ctx();
  wide.lanes = msg::kMaxLanes;
  wide.ticks = TickWindow::Any();
  // Every lane a truncated episode's final observation followed by its next one: 8192 entries.
  std::vector<msg::ObservationLane> lanes;
  for (int l = 0; l < msg::kMaxLanes; ++l) {
    lanes.push_back(Obs(static_cast<std::uint16_t>(l), 1));
    lanes.back().final_observation = true;
    lanes.push_back(Obs(static_cast<std::uint16_t>(l), 2, 4));
    lanes.back().pending = true;
    lanes.back().truncated = true;
  }
  ASSERT_EQ(lanes.size(), static_cast<std::size_t>(msg::kMaxLaneEntries));
  msg::ObservationBatch b{};
  b.run_id = 42;
  b.agent_id = 1;
  b.phase_index = 2;
  Borrow(b.lanes, lanes);
  EXPECT_OK(ValidateObservations(b, wide));
  lanes.push_back(Obs(0, 1));
  Borrow(b.lanes, lanes);
  ExpectReject(ValidateObservations(b, wide), Reason::kTooLong, {"8193", "8192"});

  std::vector<msg::ActionLane> actions;
  for (int l = 0; l < msg::kMaxLanes; ++l) actions.push_back(Act(static_cast<std::uint16_t>(l), 4));
  msg::ActionBatch a{};
  a.run_id = 42;
  a.agent_id = 1;
  a.phase_index = 2;
  Borrow(a.lanes, actions);
  EXPECT_OK(ValidateActions(a, wide));
  actions.push_back(Act(0, 4));
  Borrow(a.lanes, actions);
  ExpectReject(ValidateActions(a, wide), Reason::kTooLong, {"4097", "4096"});
}

// A length no buffer backs: the validators must refuse it before they read an entry (a read
// past `one` is an AddressSanitizer error in tools/sanitize.sh).
TEST(HostileValuesTest, HugeSequenceLengthsAreRefusedBeforeAnyEntryIsRead) {
  StepContext ctx = Ctx();
  ctx.lanes = msg::kMaxLanes;
  ctx.agent_id = 0;
  ctx.ticks = TickWindow::Any();
  for (std::uint32_t n : {std::uint32_t{msg::kMaxLaneEntries} + 1, 1u << 31,
                          std::numeric_limits<std::uint32_t>::max()}) {
    SCOPED_TRACE(n);
    msg::ObservationLane one_obs = Obs(0, 1);
    msg::ObservationBatch ob{};
    ob.run_id = 42, ob.agent_id = 1, ob.phase_index = 2;
    ob.lanes = {n, n, &one_obs, false};
    ExpectReject(ValidateObservations(ob, ctx), Reason::kTooLong);
    msg::CodeLane one_code = Code(0, 0);
    msg::CodeBatch cb{};
    cb.run_id = 42, cb.agent_id = 1, cb.phase_index = 2;
    cb.lanes = {n, n, &one_code, false};
    ExpectReject(ValidateCodes(cb, ctx), Reason::kTooLong);
    msg::DeliveredLane one_delivery = Delivery(0, 0);
    msg::DeliveredBatch db{};
    db.run_id = 42, db.agent_id = 1, db.sender_id = 2, db.phase_index = 2;
    db.lanes = {n, n, &one_delivery, false};
    ExpectReject(ValidateDelivered(db, ctx), Reason::kTooLong);
    msg::ActionLane one_action = Act(0, 0);
    msg::ActionBatch ab{};
    ab.run_id = 42, ab.agent_id = 1, ab.phase_index = 2;
    ab.lanes = {n, n, &one_action, false};
    ExpectReject(ValidateActions(ab, ctx), Reason::kTooLong);
    msg::StepResultLane one_result{};
    msg::StepResultBatch rb{};
    rb.run_id = 42, rb.phase_index = 2;
    rb.lanes = {n, n, &one_result, false};
    ExpectReject(ValidateStepResults(rb, ctx), Reason::kTooLong);
    std::uint16_t one_cell = 0;
    msg::Codebook m{};
    m.run_id = 42, m.agent_id = 1, m.scheme = saic_msg_SCHEME_SAIC, m.bits = 1, m.version = 1;
    m.grid = 4, m.goal = 6;
    m.codes = {n, n, &one_cell, false};
    CodebookContext cctx;
    cctx.run_id = 42, cctx.grid = 4, cctx.goal = 6;
    ExpectReject(ValidateCodebook(m, cctx), Reason::kTooLong);
  }
  // Within the bound yet without a buffer (never from Cyclone, but never trusted either).
  msg::ActionBatch ab{};
  ab.run_id = 42, ab.agent_id = 1, ab.phase_index = 2;
  ab.lanes = {2, 2, nullptr, false};
  ExpectReject(ValidateActions(ab, ctx), Reason::kBadValue, {"without a buffer"});
  msg::Codebook m{};
  m.run_id = 42, m.agent_id = 1, m.scheme = saic_msg_SCHEME_SAIC, m.bits = 1, m.version = 1;
  m.grid = 4, m.goal = 6;
  m.codes = {16, 16, nullptr, false};
  CodebookContext cctx;
  cctx.run_id = 42, cctx.grid = 4, cctx.goal = 6;
  ExpectReject(ValidateCodebook(m, cctx), Reason::kBadValue, {"without a buffer"});
}

TEST(HostileValuesTest, UnknownEnumsAreReportedWithTheirValue) {
  const int kMin = std::numeric_limits<int>::min(), kMax = std::numeric_limits<int>::max();
  msg::PhaseControl c{};
  c.run_id = 42;
  c.kind = saic_msg_PHASE_DONE;
  c.scheme = saic_msg_SCHEME_PAC;
  for (int raw : {kMin, -1, 6, kMax}) {
    msg::PhaseControl x = c;
    SetRaw(x.kind, raw);
    ExpectReject(ValidatePhaseControl(x, {}), Reason::kBadValue,
                 {("kind " + std::to_string(raw)).c_str()});
    x = c;
    SetRaw(x.scheme, raw);
    ExpectReject(ValidatePhaseControl(x, {}), Reason::kBadValue,
                 {("scheme " + std::to_string(raw)).c_str()});
  }
  msg::ProcessStatus s{};
  std::strcpy(s.name, "channel");
  s.role = saic_msg_ROLE_CHANNEL;
  for (int raw : {kMin, -1, kMax}) {
    msg::ProcessStatus x = s;
    SetRaw(x.role, raw);
    ExpectReject(ValidateProcessStatus(x, {}), Reason::kBadValue, {"role"});
    x = s;
    SetRaw(x.state, raw);
    ExpectReject(ValidateProcessStatus(x, {}), Reason::kBadValue, {"state"});
    x = s;
    SetRaw(x.kind, raw);
    ExpectReject(ValidateProcessStatus(x, {}), Reason::kBadValue, {"kind"});
  }
}

TEST(HostileValuesTest, NonFiniteAndSignedZeroNumbers) {
  msg::ChannelSettings s{};
  s.version = 1;
  s.erasure = -0.0;  // -0.0 == 0.0: a valid probability
  s.flip = std::numeric_limits<double>::denorm_min();
  EXPECT_OK(ValidateChannelSettings(s, {}));
  s.erasure = 1.0;
  s.flip = 1.0;
  EXPECT_OK(ValidateChannelSettings(s, {}));
  s.flip = std::nextafter(1.0, 2.0);
  ExpectReject(ValidateChannelSettings(s, {}), Reason::kBadValue, {"flip"});
  s.flip = -std::numeric_limits<double>::denorm_min();
  ExpectReject(ValidateChannelSettings(s, {}), Reason::kBadValue, {"flip"});

  StepContext ctx = Ctx();
  ctx.ticks = TickWindow::Any();
  std::vector<msg::StepResultLane> lanes(1);
  msg::StepResultBatch b{};
  b.run_id = 42;
  b.phase_index = 2;
  for (double bad : {kNaN, kInf, -kInf}) {
    lanes[0] = {};
    lanes[0].reward = bad;
    Borrow(b.lanes, lanes);
    ExpectReject(ValidateStepResults(b, ctx), Reason::kBadValue, {"not finite"});
    lanes[0] = {};
    lanes[0].episode_return = bad;
    ExpectReject(ValidateStepResults(b, ctx), Reason::kBadValue, {"not finite"});
  }
  msg::ChannelStats st{};
  for (double bad : {kNaN, kInf, -1e-300}) {
    msg::ChannelStats x = st;
    x.flipped_bits_per_s = bad;
    ExpectReject(ValidateChannelStats(x, {}), Reason::kBadValue, {"rate"});
  }
  EXPECT_OK(ValidateChannelStats(st, {}));  // all zero: a channel that carried nothing yet
}

TEST(HostileValuesTest, StringsAtTheirBounds) {
  msg::PhaseControl c{};
  c.run_id = 42;
  c.kind = saic_msg_PHASE_DONE;
  std::memset(c.config, 'a', sizeof c.config - 1);  // 63 characters and the NUL: the bound
  EXPECT_OK(ValidatePhaseControl(c, {}));
  c.config[sizeof c.config - 1] = 'a';  // unterminated
  ExpectReject(ValidatePhaseControl(c, {}), Reason::kBadValue, {"config"});

  msg::ProcessStatus s{};
  s.role = saic_msg_ROLE_CTL;
  std::memset(s.name, 'n', sizeof s.name - 1);
  std::memset(s.detail, 'd', sizeof s.detail - 1);
  EXPECT_OK(ValidateProcessStatus(s, {}));
  s.detail[sizeof s.detail - 1] = 'd';
  ExpectReject(ValidateProcessStatus(s, {}), Reason::kBadValue, {"detail"});
  s.detail[0] = '\0';
  s.name[sizeof s.name - 1] = 'n';
  ExpectReject(ValidateProcessStatus(s, {}), Reason::kBadValue, {"name"});
}

// Each reason a validator can give, with one sample that gets it.
TEST(Reasons, EveryReasonHasASampleThatGetsIt) {
  std::set<Reason> seen;
  auto note = [&](const Verdict& v) { seen.insert(v.reason); };
  auto obs = [&](auto edit, StepContext ctx = Ctx()) {
    ObsBatch ob;
    edit(ob);
    note(ValidateObservations(ob.get(), ctx));
  };
  obs([](ObsBatch& o) { o.b.run_id = 1; });
  obs([](ObsBatch& o) { o.b.phase_index = 1; });
  obs([](ObsBatch& o) { o.b.agent_id = 2; });
  obs([](ObsBatch& o) { o.b.tick = 6; });
  obs([](ObsBatch& o) { o.b.tick = 8; });
  obs([](ObsBatch& o) { o.lanes.resize(9, Obs(3, 1)); });
  obs([](ObsBatch& o) { o.lanes[4].lane = 4; });
  obs([](ObsBatch& o) { o.lanes[0].cell = 0; });
  obs([](ObsBatch& o) { o.lanes.insert(o.lanes.begin() + 2, o.lanes[2]); });
  obs([](ObsBatch& o) { std::swap(o.lanes[0], o.lanes[4]); });
  obs([](ObsBatch& o) { o.lanes[0].reward = kNaN; });
  CodeBatchOf cb;
  cb.lanes[0].code = 4;
  StepContext ch = Ctx();
  ch.ticks = TickWindow::Any();
  note(ValidateCodes(cb.get(), ch));
  ActionBatchOf ab;
  ab.lanes[0].action = 5;
  StepContext env = Ctx();
  env.agent_id = 0;
  note(ValidateActions(ab.get(), env));
  DeliveredBatchOf db;
  db.b.budget = 31;
  note(ValidateDelivered(db.get(), Ctx()));
  ObsBatch a, b;
  b.lanes.pop_back();
  note(ValidateJointObservations(a.lanes, b.lanes));
  EXPECT_EQ(seen.count(Reason::kOk), 0u);
  // foreign_writer is no validator's: the writers' filter gives it (saic/dds/pin.h, pin_test).
  EXPECT_EQ(seen.count(Reason::kForeignWriter), 0u);
  for (int i = 1; i < kNumReasons; ++i) {
    if (static_cast<Reason>(i) == Reason::kForeignWriter) continue;
    EXPECT_EQ(seen.count(static_cast<Reason>(i)), 1u) << ReasonName(static_cast<Reason>(i));
  }
}

// --- the drop counter ---------------------------------------------------------------------------

TEST(DropCounterTest, LogsTheFirstDropThenOneLinePerInterval) {
  using namespace std::chrono_literals;
  DropCounter drops(10s);
  const DropCounter::Clock::time_point t0{};  // the clock's epoch: any point works
  EXPECT_TRUE(drops.Count(Reason::kStale, t0 + 100s));
  EXPECT_EQ(drops.since_last_line(Reason::kStale), 1u);
  EXPECT_EQ(drops.Describe(Reason::kStale), "stale: first drop");
  for (int i = 1; i < 1000; ++i)  // a flood within the interval: no line
    EXPECT_FALSE(drops.Count(Reason::kStale, t0 + 100s + std::chrono::milliseconds(i)));
  EXPECT_TRUE(drops.Count(Reason::kWrongRun, t0 + 101s));   // another reason has its own first
  EXPECT_TRUE(drops.Count(Reason::kStale, t0 + 110s));      // the interval passed
  EXPECT_EQ(drops.since_last_line(Reason::kStale), 1000u);  // 999 held back + this one
  EXPECT_EQ(drops.Describe(Reason::kStale), "stale: 1000 since the last line, 1001 in all");
  EXPECT_FALSE(drops.Count(Reason::kStale, t0 + 119s));
  EXPECT_TRUE(drops.Count(Reason::kStale, t0 + 125s));
  EXPECT_EQ(drops.since_last_line(Reason::kStale), 2u);
  EXPECT_EQ(drops.count(Reason::kStale), 1003u);
  EXPECT_EQ(drops.count(Reason::kWrongRun), 1u);
  EXPECT_EQ(drops.count(Reason::kDuplicate), 0u);
  EXPECT_EQ(drops.total(), 1004u);
  EXPECT_EQ(drops.Summary(), "wrong_run 1, stale 1003");
}

TEST(DropCounterTest, OkIsNotADrop) {
  DropCounter drops;
  EXPECT_FALSE(drops.Count(Reason::kOk));
  EXPECT_EQ(drops.total(), 0u);
  EXPECT_EQ(drops.Summary(), "none");
  EXPECT_TRUE(drops.Count(Reason::kBadValue));  // with the real clock
  EXPECT_FALSE(drops.Count(Reason::kBadValue));
}

// --- the protocol's own batches ------------------------------------------------------------------

// A team for the core's RunPhase that turns each step into the batches the processes exchange,
// as the environment (observations, environment_node.cc), the agents (codes, actions) and the
// channel (deliveries) build them, and validates each one as its reader would.
class WireCheckTeam {
 public:
  WireCheckTeam(int lanes, int stuck_steps, const StepContext& ctx)
      : ctx_(ctx),
        stuck_steps_(stuck_steps),
        lanes_(static_cast<std::size_t>(lanes)),
        rng_(Rng::Stream(3, 0, 7, 0)) {}

  int stuck_steps() const { return stuck_steps_; }
  void Observe(int lane, const JointState& s, std::int64_t episode, Slot slot) {
    exchanged_ = false;
    lanes_[lane].entries.push_back({s, episode, slot});
  }
  void Learn(int lane, double reward, bool terminal, bool stuck, Slot slot) {
    Lane& ln = lanes_[lane];
    ln.pending = true;
    ln.reward = reward;
    ln.terminal = terminal;
    ln.stuck = stuck;
    ln.truncated = slot == kFinal;
  }
  void Act(int lane, std::int64_t, PerAgent& actions) {
    if (!exchanged_) Exchange();
    // Half the moves stay put, so that the stuck rule ends some episodes.
    for (int& a : actions) a = rng_.Uniform() < 0.5 ? 4 : static_cast<int>(rng_.Below(kNumActions));
    (void)lane;
  }
  void Flush() {
    for (const Lane& ln : lanes_)
      if (ln.pending) return Exchange();
  }

  std::uint64_t ticks = 0;
  std::map<std::string, int> seen;  // what kinds of entries the batches held

 private:
  struct Entry {
    JointState s;
    std::int64_t episode;
    Slot slot;
  };
  struct Lane {
    std::vector<Entry> entries;
    bool pending = false, terminal = false, stuck = false, truncated = false;
    double reward = 0.0;
  };

  void Exchange() {
    StepContext ctx = ctx_;
    ctx.ticks = TickWindow::Exactly(ticks);
    std::array<std::vector<msg::ObservationLane>, kNumAgents> obs;
    for (int i = 0; i < kNumAgents; ++i) {
      for (std::size_t l = 0; l < lanes_.size(); ++l) {
        Lane& ln = lanes_[l];
        auto outcome = [&](msg::ObservationLane& o) {
          o.pending = true;
          o.reward = ln.reward;
          o.terminated = ln.terminal && !ln.stuck;
          o.stuck = ln.stuck;
          o.truncated = ln.truncated;
        };
        bool carried = false;
        for (const Entry& e : ln.entries) {
          msg::ObservationLane o{};
          o.lane = static_cast<std::uint16_t>(l);
          o.episode = static_cast<std::uint32_t>(e.episode);
          o.step = static_cast<std::uint32_t>(e.s.step);
          o.cell = static_cast<std::uint16_t>(e.s.cell[i] + 1);
          o.final_observation = e.slot == kFinal;
          if (e.slot == kCurrent && ln.pending) outcome(o), carried = true;
          obs[i].push_back(o);
        }
        if (ln.pending && !carried) {
          msg::ObservationLane o{};
          o.lane = static_cast<std::uint16_t>(l);
          o.idle = true;
          outcome(o);
          obs[i].push_back(o);
        }
      }
      msg::ObservationBatch b{};
      b.run_id = ctx.run_id;
      b.agent_id = static_cast<std::uint16_t>(i + 1);
      b.phase_index = ctx.phase_index;
      b.tick = ticks;
      Borrow(b.lanes, obs[i]);
      StepContext reader = ctx;
      reader.agent_id = i + 1;
      const Verdict v = ValidateObservations(b, reader);
      EXPECT_TRUE(v.ok()) << "tick " << ticks << ": " << v.text;
      for (const auto& o : obs[i]) {
        if (o.final_observation) ++seen["final"];
        if (o.idle) ++seen["idle"];
        if (o.stuck) ++seen["stuck"];
        if (o.truncated) ++seen["truncated"];
        if (o.terminated) ++seen["terminated"];
      }
    }
    {
      const Verdict v = ValidateJointObservations(obs[0], obs[1]);
      EXPECT_TRUE(v.ok()) << v.text;
    }
    // Each agent's codes (2-bit), the partner's deliveries and the actions.
    for (int i = 0; i < kNumAgents; ++i) {
      std::vector<msg::CodeLane> codes;
      std::vector<msg::ActionLane> actions;
      for (const auto& o : obs[i]) {
        if (o.idle) continue;
        codes.push_back({o.episode, o.step, o.lane, static_cast<std::uint16_t>((o.cell - 1) % 4), 2,
                         o.final_observation});
        if (!o.final_observation) actions.push_back({o.episode, o.step, o.lane, 4});
      }
      msg::CodeBatch cb{};
      cb.run_id = ctx.run_id;
      cb.agent_id = static_cast<std::uint16_t>(i + 1);
      cb.phase_index = ctx.phase_index;
      cb.tick = ticks;
      Borrow(cb.lanes, codes);
      StepContext channel = ctx;
      channel.agent_id = 0;
      channel.ticks = TickWindow::Any();
      Verdict v = ValidateCodes(cb, channel);
      EXPECT_TRUE(v.ok()) << v.text;
      std::vector<msg::DeliveredLane> delivered;
      for (const auto& c : codes)
        delivered.push_back({c.episode, c.step, c.lane, static_cast<std::uint16_t>(c.code >> 1), 1,
                             0, false, true, c.final_observation});
      msg::DeliveredBatch db{};
      db.run_id = ctx.run_id;
      db.agent_id = static_cast<std::uint16_t>(2 - i);
      db.sender_id = static_cast<std::uint16_t>(i + 1);
      db.phase_index = ctx.phase_index;
      db.tick = ticks;
      db.budget = 1;
      Borrow(db.lanes, delivered);
      StepContext receiver = ctx;
      receiver.agent_id = 2 - i;
      v = ValidateDelivered(db, receiver);
      EXPECT_TRUE(v.ok()) << v.text;
      v = ValidateDeliveredMatch(obs[1 - i], delivered);
      EXPECT_TRUE(v.ok()) << v.text;
      msg::ActionBatch ab{};
      ab.run_id = ctx.run_id;
      ab.agent_id = static_cast<std::uint16_t>(i + 1);
      ab.phase_index = ctx.phase_index;
      ab.tick = ticks;
      Borrow(ab.lanes, actions);
      StepContext env = ctx;
      env.agent_id = 0;
      v = ValidateActions(ab, env);
      EXPECT_TRUE(v.ok()) << v.text;
      v = ValidateActionsMatch(obs[i], actions);
      EXPECT_TRUE(v.ok()) << v.text;
    }
    for (Lane& ln : lanes_) ln.entries.clear(), ln.pending = false;
    ++ticks;
    exchanged_ = true;
  }

  StepContext ctx_;
  int stuck_steps_;
  std::vector<Lane> lanes_;
  Rng rng_;
  bool exchanged_ = false;
};

TEST(ProtocolTest, EveryBatchOfAPhasePasses) {
  EnvironmentParams ep;
  ep.grid = 4;
  ep.goal = 6;
  ep.step_cap = 6;  // many truncations: final observations
  const Rendezvous env(ep);
  PhaseOptions opt;
  opt.episodes = 300;
  opt.lanes = 8;
  opt.record_returns = false;
  StepContext ctx;
  ctx.run_id = 5;
  ctx.phase_index = 1;
  ctx.lanes = opt.lanes;
  ctx.cells = env.num_cells();
  ctx.episodes = opt.episodes;
  WireCheckTeam team(opt.lanes, /*stuck_steps=*/3, ctx);
  RunPhase(env, team, opt);
  team.Flush();
  EXPECT_GT(team.ticks, 0u);
  for (const char* kind : {"final", "idle", "stuck", "truncated", "terminated"})
    EXPECT_GT(team.seen[kind], 0) << kind << " entries never occurred";
}

}  // namespace
}  // namespace saic::dds
