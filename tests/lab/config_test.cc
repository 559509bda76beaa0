// Config loading: every error names the file, the line and the field; every preset in
// launch/configs is a valid lab config; defaults are the spec's values.
#include <gtest/gtest.h>

#include <filesystem>
#include <ostream>
#include <string>

#include "saic/check.h"
#include "saic/files.h"

namespace saic {
namespace {

// Parses `text` and returns the InputError message ("" if it parsed).
std::string ErrorOf(const std::string& text) {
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
  EXPECT_EQ(p.bits, 1);
  EXPECT_EQ(p.budget, 3);
  EXPECT_EQ(p.rates, (std::vector<int>{1, 2}));
  EXPECT_EQ(p.q_source, QSource::kExact);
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
  const std::string err = ErrorOf(c.text);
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

}  // namespace
}  // namespace saic
