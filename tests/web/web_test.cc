// saic-web's parts without a domain: the JSON writer, the channel request's reader (every bad
// body refused with what is wrong), the Host, Origin and token rules, and the view's state and
// events from samples.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <string>
#include <variant>
#include <vector>

#include "access.h"
#include "json.h"
#include "saic/dds/sequence.h"
#include "view.h"

namespace saic::web {
namespace {

std::string ErrorOf(std::string_view body) {
  const auto r = ParseChannelRequest(body);
  return std::holds_alternative<std::string>(r) ? std::get<std::string>(r) : "";
}

TEST(WebJson, WritesObjectsArraysAndEscapes) {
  JsonWriter w;
  w.BeginObject().Key("a").Int(-3).Key("b").BeginArray().Uint(1).Number(0.5).Null().EndArray();
  w.Key("s").String("x\"y\\\n\x01").Key("nan").Number(0.0 / 0.0).Key("t").Bool(true).EndObject();
  EXPECT_EQ(w.str(), R"({"a":-3,"b":[1,0.5,null],"s":"x\"y\\\n\u0001","nan":null,"t":true})");
}

TEST(WebJson, ReadsTheChannelRequest) {
  const auto r = ParseChannelRequest(R"( {"bits": 1, "erasure": 0.1, "flip": 0} )");
  ASSERT_TRUE(std::holds_alternative<ChannelRequest>(r)) << ErrorOf(R"({"bits": 1})");
  EXPECT_EQ(std::get<ChannelRequest>(r).bits, 1);
  EXPECT_DOUBLE_EQ(std::get<ChannelRequest>(r).erasure, 0.1);
  const auto d = ParseChannelRequest(R"({"bits":30})");
  ASSERT_TRUE(std::holds_alternative<ChannelRequest>(d));
  EXPECT_EQ(std::get<ChannelRequest>(d).bits, 30);
  EXPECT_EQ(std::get<ChannelRequest>(d).flip, 0.0);
  EXPECT_EQ(std::get<ChannelRequest>(d).agent, 0);  // every sender
  const auto a = ParseChannelRequest(R"({"bits": 1, "agent": 3})");
  ASSERT_TRUE(std::holds_alternative<ChannelRequest>(a)) << ErrorOf(R"({"bits": 1, "agent": 3})");
  EXPECT_EQ(std::get<ChannelRequest>(a).agent, 3);
}

TEST(WebJson, RefusesEveryBadBodyWithWhatIsWrong) {
  EXPECT_NE(ErrorOf(R"({"bits": 31})").find("out of range"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": -1})").find("out of range"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1.5})").find("whole number"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1, "erasure": 1.5})").find("erasure 1.5 is out of range"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1, "flip": -0.1})").find("flip"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": "one"})").find("not a number"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": null})").find("not a number"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": NaN})").find("not a number"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1e999})").find("not a number"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1, "budget": 2})").find("unknown field \"budget\""),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1, "bits": 2})").find("twice"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1, "agent": 0})").find("agent 0 is out of range"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1, "agent": 5})").find("1..4"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1, "agent": 1.5})").find("agent"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1, "agent": "2"})").find("not a number"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"erasure": 0})").find("\"bits\" is missing"), std::string::npos);
  EXPECT_NE(ErrorOf("[1]").find("not a JSON object"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("not a JSON object"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1)").find("not JSON"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 1} x)").find("text after"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"bits": 01})").find("not JSON"), std::string::npos);
  const std::string large = R"({"bits": 1, "erasure": 0)" + std::string(2000, ' ') + "}";
  EXPECT_NE(ErrorOf(large).find("body too large"), std::string::npos);
}

TEST(WebAccess, HostAndOriginMustBeTheServersOwn) {
  const AccessRules r = MakeRules("127.0.0.1", 8080, {}, "");
  EXPECT_FALSE(CheckHost(r, "127.0.0.1:8080"));
  EXPECT_FALSE(CheckHost(r, "localhost:8080"));
  EXPECT_FALSE(CheckHost(r, "LocalHost:8080"));
  EXPECT_FALSE(CheckHost(r, "[::1]:8080"));
  EXPECT_TRUE(CheckHost(r, "127.0.0.1:8081"));     // another port
  EXPECT_TRUE(CheckHost(r, "evil.example:8080"));  // DNS rebinding
  EXPECT_TRUE(CheckHost(r, "127.0.0.1"));          // port 80 is not ours
  EXPECT_TRUE(CheckHost(r, ""));                   // none
  EXPECT_TRUE(CheckHost(r, "127.0.0.1:80x"));      // malformed
  EXPECT_FALSE(CheckOrigin(r, ""));                // not sent (curl): passes
  EXPECT_FALSE(CheckOrigin(r, "http://localhost:8080"));
  EXPECT_TRUE(CheckOrigin(r, "http://evil.example"));
  EXPECT_TRUE(CheckOrigin(r, "https://localhost:8080"));
  EXPECT_TRUE(CheckOrigin(r, "null"));
  const AccessRules any = MakeRules("0.0.0.0", 9000, {"saic-host"}, "t");
  EXPECT_FALSE(CheckHost(any, "saic-host:9000"));
  EXPECT_TRUE(CheckHost(any, "0.0.0.0:9000"));
}

TEST(WebAccess, TokenAndLoopback) {
  EXPECT_TRUE(IsLoopback("127.0.0.1"));
  EXPECT_TRUE(IsLoopback("127.1.2.3"));
  EXPECT_TRUE(IsLoopback("::1"));
  EXPECT_TRUE(IsLoopback("localhost"));
  EXPECT_FALSE(IsLoopback("0.0.0.0"));
  EXPECT_FALSE(IsLoopback("10.0.0.5"));
  const AccessRules open = MakeRules("127.0.0.1", 1, {}, "");
  EXPECT_TRUE(TokenMatches(open, ""));
  const AccessRules r = MakeRules("0.0.0.0", 1, {}, "0123456789abcdef");
  EXPECT_TRUE(TokenMatches(r, "Bearer 0123456789abcdef"));
  EXPECT_FALSE(TokenMatches(r, "Bearer 0123456789abcdeX"));
  EXPECT_FALSE(TokenMatches(r, "Bearer 0123456789abcde"));
  EXPECT_FALSE(TokenMatches(r, "Bearer 0123456789abcdef0"));
  EXPECT_FALSE(TokenMatches(r, "0123456789abcdef"));
  EXPECT_FALSE(TokenMatches(r, ""));
}

msg::ProcessStatus Status(const char* name, msg::Role role, int agent, int bits,
                          std::uint64_t incarnation) {
  msg::ProcessStatus s{};
  std::strcpy(s.name, name);
  s.role = role;
  s.agent_id = static_cast<std::uint16_t>(agent);
  s.bits = static_cast<std::uint8_t>(bits);
  s.incarnation = incarnation;
  s.state = saic_msg_STATE_RUNNING;
  s.kind = saic_msg_PHASE_DECENTRALIZED;
  return s;
}

TEST(WebView, StateAndEventsFollowTheSamples) {
  const auto t0 = View::Clock::now();
  View view({}, t0);
  EXPECT_EQ(view.seq(), 0u);
  view.OnStatus(Status("agent1", saic_msg_ROLE_AGENT, 1, 2, 7), t0);
  view.OnStatus(Status("environment", saic_msg_ROLE_ENVIRONMENT, 0, 0, 8), t0);
  msg::Progress p{};
  p.run_id = 1;
  p.phase_index = 2;
  p.kind = saic_msg_PHASE_DECENTRALIZED;
  p.scheme = saic_msg_SCHEME_PAC;
  p.episodes = 100;
  p.window_episodes = 2;
  p.window_mean_return = 4.0;
  view.OnProgress(p, t0);
  p.window_episodes = 2;
  p.window_mean_return = 6.0;
  view.OnProgress(p, t0);
  // The agent switches width, is lost, comes back as a new incarnation.
  view.OnStatus(Status("agent1", saic_msg_ROLE_AGENT, 1, 1, 7), t0);
  view.OnStatusGone("agent1", t0);
  view.OnStatus(Status("agent1", saic_msg_ROLE_AGENT, 1, 1, 9), t0);
  const std::string s = view.StateJson();
  // The environment first (the table's order), then agent1.
  EXPECT_LT(s.find("\"name\":\"environment\""), s.find("\"name\":\"agent1\""));
  EXPECT_NE(s.find("\"return_average\":5"), std::string::npos) << s;  // (2*4 + 2*6) / 4
  EXPECT_NE(s.find("\"type\":\"phase\""), std::string::npos);
  EXPECT_NE(s.find("\"type\":\"width\""), std::string::npos);
  EXPECT_NE(s.find("\"type\":\"lost\""), std::string::npos);
  EXPECT_NE(s.find("\"type\":\"restart\""), std::string::npos);
  EXPECT_NE(s.find("\"restarts\":1"), std::string::npos);
  std::atomic<bool> stop{false};
  const auto events = view.EventsAfter(0, std::chrono::milliseconds(0), stop);
  ASSERT_TRUE(events);
  EXPECT_EQ(events->back().seq, view.seq());
  const auto none = view.EventsAfter(view.seq(), std::chrono::milliseconds(10), stop);
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->empty());
}

// Every process's lane-steps/s: its ticks/s times the lanes per tick of the environment's
// progress in the same phase; none for a process of another phase or one not running.
TEST(WebView, LaneStepsPerSecondOfEveryProcess) {
  const auto t0 = View::Clock::now();
  View view({}, t0);
  msg::Progress p{};
  p.run_id = 1;
  p.phase_index = 2;
  p.kind = saic_msg_PHASE_DECENTRALIZED;
  p.tick = 10;
  p.lane_steps = 640;  // 64 lanes
  view.OnProgress(p, t0);
  auto status = [](const char* name, std::uint32_t phase, msg::ProcessState state) {
    msg::ProcessStatus s = Status(name, saic_msg_ROLE_CHANNEL, 0, 0, 1);
    s.run_id = 1;
    s.phase_index = phase;
    s.ticks_per_s = 100.0;
    s.state = state;
    return s;
  };
  view.OnStatus(status("channel", 2, saic_msg_STATE_RUNNING), t0);
  EXPECT_NE(view.StateJson().find("\"lane_steps_per_s\":6400"), std::string::npos)
      << view.StateJson();
  view.OnStatus(status("channel", 3, saic_msg_STATE_RUNNING), t0);
  EXPECT_EQ(view.StateJson().find("\"lane_steps_per_s\":6400"), std::string::npos);
  view.OnStatus(status("channel", 2, saic_msg_STATE_READY), t0);
  EXPECT_EQ(view.StateJson().find("\"lane_steps_per_s\":6400"), std::string::npos);
  EXPECT_NE(view.StateJson().find("\"lane_steps_per_s\":null"), std::string::npos);
}

TEST(WebView, AStreamThatFellBehindStartsAgain) {
  ViewLimits limits;
  limits.events = 4;
  View view(limits);
  for (int i = 0; i < 10; ++i) view.OnDrop(saic::dds::Reason::kStale);
  std::atomic<bool> stop{false};
  EXPECT_FALSE(view.EventsAfter(0, std::chrono::milliseconds(0), stop));
  EXPECT_TRUE(view.EventsAfter(6, std::chrono::milliseconds(0), stop));
}

TEST(WebView, AcknowledgesByRequestId) {
  View view;
  const auto now = View::Clock::now();
  msg::ChannelStats st{};
  st.run_id = 1;
  st.settings_version = 4;
  st.settings_tick = 100;
  st.settings_request_id = 0xaa;
  st.budget = 1;
  view.OnChannel(st, now);
  const auto soon = now + std::chrono::milliseconds(10);
  const auto mine = view.AwaitApplied(0xaa, 4, now, soon);
  ASSERT_TRUE(mine);
  EXPECT_EQ(mine->from_tick, 100u);
  // Another request took version 4: not ours.
  const auto theirs = view.AwaitApplied(0xbb, 4, now, soon);
  ASSERT_TRUE(theirs);
  EXPECT_EQ(theirs->request_id, 0xaau);
  EXPECT_FALSE(view.AwaitApplied(0xcc, 5, now, soon));
  // A version seen before the request began (an earlier channel's) is not an answer to it.
  EXPECT_FALSE(view.AwaitApplied(0xdd, 4, now + std::chrono::milliseconds(1), soon));
  ASSERT_TRUE(view.Channel(std::chrono::seconds(3)));
}

// Every sender's budget: copied out of the sample (whose buffer is DDS's), in the state, the
// rate mark and the acknowledgement.
TEST(WebView, BudgetsPerSender) {
  View view;
  const auto now = View::Clock::now();
  msg::ChannelStats st{};
  st.run_id = 1;
  st.settings_version = 2;
  st.settings_request_id = 0xab;
  st.budget = 1;
  {
    std::vector<std::uint16_t> budgets{2, 1, 2};
    saic::dds::Borrow(st.sender_budgets, budgets);
    view.OnChannel(st, now);
    budgets.assign(3, 9);  // the sample's buffer changes: the view kept its own copy
  }
  std::vector<int> senders;
  const auto c = view.Channel(std::chrono::seconds(3), &senders);
  ASSERT_TRUE(c);
  EXPECT_EQ(senders, (std::vector<int>{2, 1, 2}));
  EXPECT_EQ(c->sender_budgets._length, 0u);  // not a view into a buffer that is gone
  const auto mine = view.AwaitApplied(0xab, 2, now, now + std::chrono::milliseconds(10));
  ASSERT_TRUE(mine);
  EXPECT_EQ(mine->sender_budgets, (std::vector<int>{2, 1, 2}));
  EXPECT_NE(view.StateJson().find(R"("sender_budgets":[2,1,2])"), std::string::npos)
      << view.StateJson();
}

}  // namespace
}  // namespace saic::web
