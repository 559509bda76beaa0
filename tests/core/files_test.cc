// Tests of the files layer (core/include/saic/files.h). Configs: defaults are the spec's values,
// every error names the file, the line and the field, every preset in launch/configs is a valid
// lab config. Codebook, Q-table and result files: round trips, durable atomic writes (and the
// removal of the temporary files a killed writer leaves), and a clear error for every kind of bad
// file (truncated, wrong type, wrong version, another grid, out-of-range codes).
#include "saic/files.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "saic/check.h"

namespace saic {
namespace {

namespace fs = std::filesystem;

class Files : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("saic_files_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// --- configs ---------------------------------------------------------------------------------

// Parses a config `text` and returns the InputError message ("" if it parsed).
std::string ConfigErrorOf(const std::string& text) {
  try {
    ParseConfig(text, "cfg.pbtxt");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsAreTheSpec) {
  const ExperimentParams p = ParseConfig("", "empty.pbtxt");
  EXPECT_EQ(p.environment.grid, 8);
  EXPECT_EQ(p.environment.goal, 22);
  EXPECT_DOUBLE_EQ(p.environment.reward_one, 1.0);
  EXPECT_DOUBLE_EQ(p.environment.reward_both, 10.0);
  EXPECT_DOUBLE_EQ(p.environment.gamma, 0.9);
  EXPECT_EQ(p.episodes, 200000);
  EXPECT_DOUBLE_EQ(p.centralized.alpha, 0.07);
  EXPECT_DOUBLE_EQ(p.centralized.ucb_c, 12.5);
  EXPECT_DOUBLE_EQ(p.decentralized.alpha, 0.07);
  EXPECT_EQ(p.bits, 2);
  EXPECT_EQ(p.budget, 2);
  EXPECT_EQ(p.rates, (std::vector<int>{1, 2, 3}));
}

TEST(Config, ReadsValues) {
  const ExperimentParams p = ParseConfig(
      "environment { grid: 5 goal: 7 }\ntraining { episodes: 1234 lanes: 3 }\n"
      "decentralized { update: HYSTERETIC alpha: 0.2 exploration: EPSILON_GREEDY }\n"
      "communication { bits: 1 budget: 3 rates: [1, 2] }\ncodebook { q_source: EXACT }\n",
      "x");
  EXPECT_EQ(p.environment.grid, 5);
  EXPECT_EQ(p.environment.goal, 7);
  EXPECT_EQ(p.episodes, 1234);
  EXPECT_EQ(p.lanes, 3);
  EXPECT_EQ(p.decentralized.update, UpdateRule::kHysteretic);
  EXPECT_EQ(p.decentralized.exploration, Exploration::kEpsilonGreedy);
  EXPECT_DOUBLE_EQ(p.decentralized.alpha, 0.2);
  EXPECT_EQ(p.decentralized.epsilon_visits, 0.0);
  EXPECT_EQ(ParseConfig("centralized { exploration: EPSILON_GREEDY epsilon_visits: 500 }\n", "v")
                .centralized.epsilon_visits,
            500.0);
  EXPECT_EQ(p.bits, 1);
  EXPECT_EQ(p.budget, 3);
  EXPECT_EQ(p.rates, (std::vector<int>{1, 2}));
  EXPECT_EQ(p.q_source, QSource::kExact);
  EXPECT_EQ(p.pac_weights, PacWeights::kStart);
  const ExperimentParams occupancy =
      ParseConfig("codebook { q_source: POLICY pac_weights: OCCUPANCY }\n", "y");
  EXPECT_EQ(occupancy.pac_weights, PacWeights::kOccupancy);
  EXPECT_NE(ConfigErrorOf("codebook { q_source: EXACT pac_weights: OCCUPANCY }\n"), "");
}

struct Case {
  const char* name;  // the ctest name's last part
  const char* text;
  const char* where;  // "file:line:col: field"
  const char* what;   // part of the message
};

// Failure messages show the case and its config text (on one line), not the struct's bytes.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name << ": \"";
  for (const char* p = c.text; *p != '\0'; ++p)
    *os << (*p == '\n' ? std::string("\\n") : std::string(1, *p));
  *os << '"';
}

std::string CaseName(const ::testing::TestParamInfo<Case>& info) { return info.param.name; }

class ConfigError : public ::testing::TestWithParam<Case> {};

TEST_P(ConfigError, NamesFileLineAndField) {
  const Case& c = GetParam();
  const std::string err = ConfigErrorOf(c.text);
  ASSERT_FALSE(err.empty()) << "accepted: " << c.text;
  EXPECT_NE(err.find(c.where), std::string::npos) << err;
  EXPECT_NE(err.find(c.what), std::string::npos) << err;
}

INSTANTIATE_TEST_SUITE_P(
    All, ConfigError,
    ::testing::Values(
        Case{"syntax_error", "environment { grid: 8\n", "cfg.pbtxt:2:", "Expected"},
        Case{"unknown_field", "environment { grid: 8 }\nbogus: 3\n", "cfg.pbtxt:2:", "bogus"},
        Case{"unknown_nested_field", "environment {\n  grid: 8\n  colour: 2\n}\n",
             "cfg.pbtxt:3:", "colour"},
        Case{"goal_outside_grid", "environment {\n  grid: 8\n  goal: 70\n}\n",
             "cfg.pbtxt:3:3: environment.goal", "outside the 8x8 grid"},
        Case{"default_goal_outside_small_grid", "environment { grid: 4 }\n",
             "cfg.pbtxt:1:1: environment.goal (not set: the default)",
             "22 is outside the 4x4 grid"},
        Case{"goal_zero", "environment { goal: 0 }\n", "cfg.pbtxt:1:15: environment.goal",
             "outside"},
        Case{"bits_zero", "communication {\n  bits: 0\n}\n", "cfg.pbtxt:2:3: communication.bits",
             ">= 1"},
        Case{"bits_over_budget", "communication { bits: 3 budget: 2 }\n",
             "cfg.pbtxt:1:17: communication.bits", "exceeds the channel budget"},
        Case{"default_bits_over_budget", "communication { budget: 1 }\n",
             "cfg.pbtxt:1:17: communication.budget", "exceeds the channel budget"},
        Case{"widths_not_one_per_agent",
             "environment { agents: 3 }\ncommunication {\n  bits: [1, 2]\n}\n",
             "cfg.pbtxt:3:3: communication.bits", "one per agent (3)"},
        Case{"widths_negative", "communication { bits: [2, -1] }\n", "communication.bits", ">= 0"},
        Case{"widths_all_silent", "communication { bits: [0, 0] }\n", "communication.bits",
             "nocomm"},
        Case{"widths_over_budget", "communication { bits: [1, 3] budget: 2 }\n",
             "communication.bits", "B = 3 exceeds the channel budget C = 2"},
        // The second combination is wrong: the error names its line, not the first's.
        Case{"combination_not_one_per_agent",
             "environment { agents: 3 }\ncommunication {\n  combinations { bits: [2, 1, 2] }\n"
             "  combinations { bits: [1, 2] }\n}\n",
             "cfg.pbtxt:4:18: communication.combinations[1].bits", "one per agent (3)"},
        Case{"combination_too_wide", "communication { combinations { bits: [17, 1] } }\n",
             "communication.combinations[0].bits", "B = 17 is outside 0..16"},
        Case{"combination_silent", "communication { combinations { bits: [0, 0] } }\n",
             "communication.combinations[0].bits", "every sender silent"},
        Case{"combination_empty", "communication { combinations { } }\n",
             "communication.combinations[0]", "0 widths"},
        Case{"from_agents_three", "codebook {\n  from_agents: 3\n}\n",
             "cfg.pbtxt:2:3: codebook.from_agents", "0 (the run's own task) or 2"},
        Case{"shaping_without_one_arrival_reward",
             "environment { reward_one: 0 }\ndecentralized { reward_shaping: ARRIVALS }\n",
             "cfg.pbtxt:2:17: decentralized.reward_shaping", "both must be > 0"},
        Case{"joint_states_over_int", "environment { agents: 3\n grid: 40 }\n",
             "cfg.pbtxt:1:15: environment.agents", "more than 2^31 - 1"},
        Case{"occupancy_of_the_exact_q", "codebook { q_source: EXACT\npac_weights: OCCUPANCY }\n",
             "cfg.pbtxt:2:1: codebook.pac_weights", "LEARNED or POLICY"},
        Case{"own_arrivals_of_one_joint_learner",
             "\ncentralized { reward_shaping: OWN_ARRIVALS }\n",
             "cfg.pbtxt:2:15: centralized.reward_shaping", "no arrival of its own"},
        Case{"centralized_alpha_zero", "centralized { alpha: 0 }\n",
             "cfg.pbtxt:1:15: centralized.alpha", "(0,1]"},
        Case{"decentralized_alpha_over_one", "\n\ndecentralized { alpha: 1.5 }\n",
             "cfg.pbtxt:3:17: decentralized.alpha", "(0,1]"},
        Case{"full_information_alpha_negative", "full_information { alpha: -0.1 }\n",
             "full_information.alpha", "(0,1]"},
        Case{"gamma_one", "environment { gamma: 1.0 }\n", "cfg.pbtxt:1:15: environment.gamma",
             "[0,1)"},
        Case{"gamma_negative", "environment { gamma: -0.5 }\n", "environment.gamma", "[0,1)"},
        Case{"episodes_zero", "training { episodes: 0 }\n", "cfg.pbtxt:1:12: training.episodes",
             ">= 1"},
        Case{"lanes_zero", "training { lanes: 0 }\n", "training.lanes", "1..4096"},
        Case{"format_version_unknown", "format_version: 7\n", "cfg.pbtxt:1:1: format_version",
             "not supported"},
        Case{"epsilon_end_over_one", "decentralized { epsilon_end: 2 }\n",
             "decentralized.epsilon_end", "[0,1]"},
        Case{"epsilon_visits_negative",
             "centralized { exploration: EPSILON_GREEDY epsilon_visits: -5 }\n",
             "cfg.pbtxt:1:43: centralized.epsilon_visits", ">= 0"},
        Case{"epsilon_visits_with_ucb", "centralized { epsilon_visits: 500 }\n",
             "cfg.pbtxt:1:15: centralized.epsilon_visits", "EPSILON_GREEDY only"},
        Case{"grid_not_an_integer", "environment { grid: \"big\" }\n",
             "cfg.pbtxt:1:21:", "Expected integer"},
        Case{"update_unknown", "decentralized { update: SOMETIMES }\n",
             "cfg.pbtxt:1:", "SOMETIMES"},
        Case{"start_weights_wrong_count",
             "environment {\n  grid: 2 goal: 1\n  start_weights: [1, 1, 1]\n}\n",
             "cfg.pbtxt:3:3: environment.start_weights", "3 entries"},
        Case{"start_weights_all_zero",
             "environment { grid: 2 goal: 1 start_weights: [0, 0, 0, 0] }\n",
             "environment.start_weights", "all zero"},
        Case{"start_weights_on_the_goal",
             "environment { grid: 2 goal: 1 start_weights: [1, 1, 1, 1] }\n",
             "environment.start_weights", "goal cell 1"}),
    CaseName);

// communication { bits } holds one width for every sender or one per sender.
TEST(Config, AWidthPerSender) {
  const ExperimentParams uneven = ParseConfig("communication { bits: [0, 2] }\n", "x");
  EXPECT_EQ(uneven.bits, 2);  // the largest
  EXPECT_EQ(uneven.widths, (std::vector<int>{0, 2}));
  const ExperimentParams alike = ParseConfig("communication { bits: [2, 2] }\n", "x");
  EXPECT_EQ(alike.bits, 2);
  EXPECT_TRUE(alike.widths.empty());  // every sender at bits: today's run
  const ExperimentParams three =
      ParseConfig("environment { agents: 3 }\ncommunication { bits: [1, 0, 1] }\n", "x");
  EXPECT_EQ(three.widths, (std::vector<int>{1, 0, 1}));
  EXPECT_EQ(ParseConfig("", "x").bits, 2);
  EXPECT_EQ(ParseConfig("decentralized { reward_shaping: ARRIVALS }", "x").decentralized.shaping,
            RewardShaping::kArrivals);
  EXPECT_EQ(
      ParseConfig("decentralized { reward_shaping: OWN_ARRIVALS }", "x").decentralized.shaping,
      RewardShaping::kOwnArrivals);
  EXPECT_EQ(ParseConfig("", "x").decentralized.shaping, RewardShaping::kNone);
  EXPECT_TRUE(ParseConfig("", "x").widths.empty());
}

// communication { combinations } lists the width combinations trained for switching, each one
// width for every sender or one per sender; none by default.
TEST(Config, WidthCombinations) {
  const ExperimentParams p = ParseConfig(
      "environment { agents: 3 }\n"
      "communication { combinations { bits: [2, 1, 2] } combinations { bits: 1 } }\n",
      "x");
  ASSERT_EQ(p.combinations.size(), 2u);
  EXPECT_EQ(p.combinations[0], (std::vector<int>{2, 1, 2}));
  EXPECT_EQ(CombinationWidths(p.combinations[1], 3), (std::vector<int>{1, 1, 1}));
  EXPECT_EQ(CombinationWidths(p.combinations[0], 3), (std::vector<int>{2, 1, 2}));
  EXPECT_TRUE(ParseConfig("", "x").combinations.empty());
  // The core's own check (a team size given later, --agents): K widths or one.
  ExperimentParams four = p;
  four.environment.agents = 4;
  EXPECT_THROW(Validate(four), InputError);
  // One width for all is written as one value, in files, plans and logs alike.
  EXPECT_FALSE(Uneven(std::vector<int>{1, 1, 1}));
  EXPECT_TRUE(Uneven(std::vector<int>{2, 1, 2}));
  EXPECT_EQ(WidthsText(std::vector<int>{1, 1, 1}), "1");
  EXPECT_EQ(WidthsText(std::vector<int>{2, 1, 2}), "2,1,2");
  EXPECT_EQ(WidthsText(std::vector<int>{0, 2}, '-'), "0-2");
}

TEST(Config, MissingFileIsAnInputError) {
  EXPECT_THROW(LoadConfig("/nonexistent/x.pbtxt"), InputError);
}

TEST(Config, EveryPresetIsValid) {
  int n = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(SAIC_CONFIG_DIR)) {
    if (entry.path().extension() != ".pbtxt") continue;
    SCOPED_TRACE(entry.path().string());
    pb::ExperimentConfig raw;
    EXPECT_NO_THROW(LoadConfig(entry.path().string(), &raw));
    ++n;
  }
  EXPECT_GE(n, 3);  // paper, authors, best at least, and the study variants
}

// --- codebook, Q-table and result files ------------------------------------------------------

TEST_F(Files, CodebookRoundTrip) {
  const Rendezvous env(EnvironmentParams{});
  Codebook cb{2, {}};
  for (int c = 0; c < env.num_cells(); ++c) cb.code.push_back(c % 4);
  WriteMessage(Path("cb"), CodebookToProto(cb, env, "saic", 1));
  pb::Codebook m;
  ReadMessage(Path("cb.pb"), &m);
  const Codebook back = CodebookFromProto(m, env, Path("cb.pb"));
  EXPECT_EQ(back.bits, 2);
  EXPECT_EQ(back.code, cb.code);
  EXPECT_TRUE(fs::exists(Path("cb.json")));
  const std::string json = ReadFile(Path("cb.json"));
  EXPECT_NE(json.find("\"scheme\": \"saic\""), std::string::npos) << json;
}

TEST_F(Files, BadCodebooksAreRefusedWithTheFileName) {
  const Rendezvous env(EnvironmentParams{});
  Codebook cb{1, std::vector<int>(static_cast<std::size_t>(env.num_cells()), 1)};
  const pb::Codebook good = CodebookToProto(cb, env, "saic", 1);
  {  // another grid
    EnvironmentParams four;
    four.grid = 4;
    four.goal = 6;
    const Rendezvous small(four);
    const std::string e = ErrorOf([&] { CodebookFromProto(good, small, "a.pb"); });
    EXPECT_NE(e.find("a.pb"), std::string::npos) << e;
    EXPECT_NE(e.find("8x8"), std::string::npos) << e;
  }
  {  // wrong version
    pb::Codebook m = good;
    m.set_format_version(9);
    EXPECT_NE(ErrorOf([&] { CodebookFromProto(m, env, "v.pb"); }).find("version"),
              std::string::npos);
  }
  {  // code out of range
    pb::Codebook m = good;
    m.set_code(5, 7);
    const std::string e = ErrorOf([&] { CodebookFromProto(m, env, "r.pb"); });
    EXPECT_NE(e.find("cell 6"), std::string::npos) << e;
  }
  {  // wrong size
    pb::Codebook m = good;
    m.mutable_code()->RemoveLast();
    EXPECT_NE(ErrorOf([&] { CodebookFromProto(m, env, "s.pb"); }).find("63 cells"),
              std::string::npos);
  }
}

TEST_F(Files, TruncatedOrForeignFilesAreRefused) {
  pb::Result r;
  r.set_format_version(1);
  r.set_scheme("saic");
  r.set_objective(6.1);
  WriteMessage(Path("result"), r);
  std::string bytes = ReadFile(Path("result.pb"));
  {
    std::ofstream(Path("truncated.pb"), std::ios::binary) << bytes.substr(0, bytes.size() - 3);
    pb::Result back;
    const std::string e = ErrorOf([&] { ReadMessage(Path("truncated.pb"), &back); });
    EXPECT_NE(e.find("truncated.pb"), std::string::npos) << e;
  }
  {
    std::ofstream(Path("text.pb"), std::ios::binary) << "this is not a protobuf \xff\xff\xff";
    pb::Codebook back;
    EXPECT_FALSE(ErrorOf([&] { ReadMessage(Path("text.pb"), &back); }).empty());
  }
  EXPECT_FALSE(ErrorOf([&] {
                 pb::Result x;
                 ReadMessage(Path("missing.pb"), &x);
               }).empty());
}

// A string field from the file shows on the error's one line, however it is made (a fuzz
// finding: a scheme of newlines).
TEST_F(Files, AResultsUnknownSchemeIsShownOnOneLine) {
  pb::Result r;
  r.set_format_version(kResultFormat);
  r.set_scheme("sa\nic\n");
  const std::string e = ErrorOf([&] { CheckResult(r, "r.pb"); });
  EXPECT_EQ(e, "r.pb: unknown scheme 'sa\\x0aic\\x0a'");
}

// A result's widths per sender are for a scheme with B, two or more, and reach its bits.
TEST_F(Files, AResultsWidthsPerSenderAreChecked) {
  pb::Result r;
  r.set_format_version(kResultFormat);
  r.set_scheme("saic");
  r.set_bits(2);
  r.set_episodes(10);
  r.set_lanes(1);
  r.set_optimum(6.0);
  r.set_objective(3.0);
  r.set_normalized(0.5);
  r.add_widths(0);
  r.add_widths(2);
  EXPECT_NO_THROW(CheckResult(r, "r.pb"));
  r.set_widths(1, 1);
  EXPECT_NE(ErrorOf([&] { CheckResult(r, "r.pb"); }).find("reach 1, bits is 2"), std::string::npos);
  r.clear_widths();
  r.add_widths(2);
  EXPECT_NE(ErrorOf([&] { CheckResult(r, "r.pb"); }).find("1 widths per sender"),
            std::string::npos);
}

TEST_F(Files, AtomicWriteLeavesNoTemporaryAndReplacesWhole) {
  WriteFileAtomically(Path("a.txt"), "first");
  WriteFileAtomically(Path("a.txt"), "second");
  EXPECT_EQ(ReadFile(Path("a.txt")), "second");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  // A folder that does not exist: an error, and nothing is created.
  EXPECT_THROW(WriteFileAtomically(Path("no/such/dir/b.txt"), "x"), InputError);
  EXPECT_FALSE(fs::exists(Path("no")));
}

// The names in the test folder, sorted.
std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST_F(Files, DurableWriteIsOnByDefault) { EXPECT_TRUE(DurableWrites()); }

TEST_F(Files, TemporaryIsBesideTheTargetAndNamedByThePid) {
  EXPECT_EQ(TemporaryPath(Path("r.pb")),
            (dir_ / (".r.pb.tmp." + std::to_string(::getpid()))).string());
}

TEST_F(Files, WriteMessageWritesTheJsonAndThePb) {
  pb::Result r;
  r.set_scheme("pac");
  WriteMessage(Path("result"), r);
  EXPECT_EQ(Names(dir_), (std::vector<std::string>{"result.json", "result.pb"}));
  pb::Result back;
  ReadMessage(Path("result.pb"), &back);
  EXPECT_EQ(back.scheme(), "pac");
  EXPECT_NE(ReadFile(Path("result.json")).find("\"pac\""), std::string::npos);
}

// A message larger than kJsonViewMaxBytes (a centralized Q-table of three agents) gets no
// view: WriteMessage returns false, writes the .pb alone and removes an older .json of that
// base, which would otherwise sit beside a .pb it does not describe.
TEST_F(Files, ALargeMessageGetsNoJsonAndLosesAnOldOne) {
  pb::QTable small;
  small.set_scheme("centralized");
  small.add_q(1.5);
  EXPECT_TRUE(WriteMessage(Path("qtable"), small));
  EXPECT_EQ(Names(dir_), (std::vector<std::string>{"qtable.json", "qtable.pb"}));
  pb::QTable large;
  large.set_scheme("centralized");
  // Packed doubles: 8 bytes each, plus a few of tag and length: just over the bound.
  large.mutable_q()->Resize(static_cast<int>(kJsonViewMaxBytes / sizeof(double)) + 1, 0.25);
  ASSERT_GT(large.ByteSizeLong(), kJsonViewMaxBytes);
  EXPECT_FALSE(WriteMessage(Path("qtable"), large));
  EXPECT_EQ(Names(dir_), (std::vector<std::string>{"qtable.pb"}));
  pb::QTable back;
  ReadMessage(Path("qtable.pb"), &back);
  EXPECT_EQ(back.q_size(), large.q_size());
  // A small one again: the view is back.
  EXPECT_TRUE(WriteMessage(Path("qtable"), small));
  EXPECT_EQ(Names(dir_), (std::vector<std::string>{"qtable.json", "qtable.pb"}));
}

TEST_F(Files, WriteErrorsNameThePathAndTheReason) {
  // A folder that is a file: refused for root too.
  WriteFileAtomically(Path("plain"), "x");
  const std::string e = ErrorOf([&] { WriteFileAtomically(Path("plain/b.txt"), "x"); });
  EXPECT_NE(e.find(Path("plain/.b.txt.tmp.")), std::string::npos) << e;
  EXPECT_NE(e.find(std::strerror(ENOTDIR)), std::string::npos) << e;
  // A folder without write permission (root writes anyway, so only checked for a user).
  fs::create_directories(Path("locked"));
  ::chmod(Path("locked").c_str(), 0500);
  if (::geteuid() != 0) {
    const std::string l = ErrorOf([&] { WriteFileAtomically(Path("locked/c.txt"), "x"); });
    EXPECT_NE(l.find(Path("locked/.c.txt.tmp.")), std::string::npos) << l;
    EXPECT_NE(l.find(std::strerror(EACCES)), std::string::npos) << l;
    EXPECT_TRUE(fs::is_empty(Path("locked")));
  }
  ::chmod(Path("locked").c_str(), 0700);
  // A target that is a folder: the rename fails, named, and the temporary file goes.
  fs::create_directories(Path("taken/inside"));
  const std::string t = ErrorOf([&] { WriteFileAtomically(Path("taken"), "x"); });
  EXPECT_NE(t.find(Path("taken") + ": cannot rename"), std::string::npos) << t;
  EXPECT_EQ(Names(dir_), (std::vector<std::string>{"locked", "plain", "taken"}));
}

TEST_F(Files, StaleTemporariesOfWritersThatEndedAreRemoved) {
  // A pid that no longer runs: a child that has ended and been reaped.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);
  const std::string dead = std::to_string(child), mine = std::to_string(::getpid());
  for (const std::string& name : std::vector<std::string>{
           ".a.pb.tmp." + dead, ".b.ckpt.tmp." + mine, "c.txt", ".tmp." + dead, ".d.tmp.x1"})
    WriteFileAtomically(Path(name), "x");
  const auto removed = RemoveStaleTemporaries(dir_.string());
  EXPECT_EQ(removed, (std::vector<std::string>{Path(".a.pb.tmp." + dead)}));
  EXPECT_EQ(Names(dir_), (std::vector<std::string>{".b.ckpt.tmp." + mine, ".d.tmp.x1",
                                                   ".tmp." + dead, "c.txt"}));
  EXPECT_TRUE(RemoveStaleTemporaries(dir_.string()).empty());
  EXPECT_NE(ErrorOf([&] { RemoveStaleTemporaries(Path("none")); }).find(Path("none")),
            std::string::npos);
}

// An appended file: what Sync wrote is there, its length returned; opened again at a length
// Sync returned (a resume from a checkpoint), it is cut back to that length and goes on from it.
TEST_F(Files, AppendFileIsCutBackToTheLengthACheckpointRecorded) {
  const std::string path = Path("returns.csv");
  std::uint64_t header = 0, synced = 0;
  {
    AppendFile f(path, 0);
    f.Append("episode,return\n");
    header = f.Sync();
    f.Append("0,1\n");
    f.Append("1,0.9\n");
    synced = f.Sync();
    f.Append("2,0.81\n");  // after the checkpoint: in the file or not, cut on resume
    f.Sync();
    f.Append("3,0.5\n");  // never synced
  }
  EXPECT_EQ(header, 15u);
  EXPECT_EQ(synced, 15u + 4u + 6u);
  EXPECT_EQ(ReadFile(path), "episode,return\n0,1\n1,0.9\n2,0.81\n");
  {
    AppendFile f(path, synced);
    f.Append("2,0.81\n");
    EXPECT_EQ(f.Sync(), synced + 7u);
  }
  EXPECT_EQ(ReadFile(path), "episode,return\n0,1\n1,0.9\n2,0.81\n");
  // Shorter than the checkpoint says: refused, naming the file; unchanged.
  const std::string e = ErrorOf([&] { AppendFile f(path, 1000); });
  EXPECT_NE(e.find(path + ": 32 bytes, the checkpoint wrote 1000"), std::string::npos) << e;
  EXPECT_EQ(ReadFile(path).size(), 32u);
  // Length 0: a new file, but only once something is written out.
  {
    AppendFile f(path, 0);
    f.Append("x");
  }
  EXPECT_EQ(ReadFile(path).size(), 32u);
  {
    AppendFile f(path, 0);
    EXPECT_EQ(f.Sync(), 0u);
  }
  EXPECT_EQ(ReadFile(path), "");
  // None: nothing happens.
  AppendFile none;
  none.Append("x");
  EXPECT_FALSE(none.enabled());
  EXPECT_EQ(none.Sync(), 0u);
  EXPECT_NE(ErrorOf([&] { AppendFile(Path("no/such/dir/r.csv"), 0).Sync(); }).find("no/such/dir"),
            std::string::npos);
}

}  // namespace
}  // namespace saic
