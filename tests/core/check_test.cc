// Tests of the core's always-on checks (core/include/saic/check.h): a failed check throws
// CheckError naming the file, the line, the expression and both values; a passing one does
// nothing; each operand is evaluated once; CheckError (a programming error) and InputError
// (bad outside input) are distinct types.
#include "saic/check.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <type_traits>

namespace saic {
namespace {

static_assert(std::is_base_of_v<std::logic_error, CheckError>);
static_assert(std::is_base_of_v<std::runtime_error, InputError>);
static_assert(!std::is_base_of_v<CheckError, InputError> &&
              !std::is_base_of_v<InputError, CheckError>);

// Runs f and returns the CheckError's message ("" when nothing was thrown).
template <class F>
std::string CheckMessage(F&& f) {
  try {
    f();
  } catch (const CheckError& e) {
    return e.what();
  }
  return "";
}

TEST(CheckTest, PassingChecksDoNothing) {
  EXPECT_NO_THROW(SAIC_CHECK(1 + 1 == 2));
  EXPECT_NO_THROW(SAIC_CHECK_EQ(3, 3));
  EXPECT_NO_THROW(SAIC_CHECK_NE(3, 4));
  EXPECT_NO_THROW(SAIC_CHECK_LT(3, 4));
  EXPECT_NO_THROW(SAIC_CHECK_LE(4, 4));
  EXPECT_NO_THROW(SAIC_CHECK_GT(5, 4));
  EXPECT_NO_THROW(SAIC_CHECK_GE(4, 4));
}

TEST(CheckTest, AFailedCheckNamesFileLineAndExpression) {
  const int line = __LINE__ + 1;
  const std::string m = CheckMessage([] { SAIC_CHECK(2 < 1); });
  EXPECT_EQ(m, std::string(__FILE__) + ":" + std::to_string(line) + ": check failed: 2 < 1");
}

TEST(CheckTest, AFailedComparisonShowsBothValues) {
  const int lanes = 0, episodes = 7;
  const int line = __LINE__ + 1;
  const std::string m = CheckMessage([&] { SAIC_CHECK_GE(lanes, episodes); });
  EXPECT_EQ(m, std::string(__FILE__) + ":" + std::to_string(line) +
                   ": check failed: lanes >= episodes (0 vs 7)");
  EXPECT_NE(
      CheckMessage([] { SAIC_CHECK_EQ(std::string("a"), std::string("b")); }).find("(a vs b)"),
      std::string::npos);
}

// Each comparison fails exactly on its boundary.
TEST(CheckTest, EachComparisonFailsWhereItShould) {
  EXPECT_THROW(SAIC_CHECK_EQ(3, 4), CheckError);
  EXPECT_THROW(SAIC_CHECK_NE(4, 4), CheckError);
  EXPECT_THROW(SAIC_CHECK_LT(4, 4), CheckError);
  EXPECT_THROW(SAIC_CHECK_LE(5, 4), CheckError);
  EXPECT_THROW(SAIC_CHECK_GT(4, 4), CheckError);
  EXPECT_THROW(SAIC_CHECK_GE(3, 4), CheckError);
  EXPECT_THROW(SAIC_CHECK(false), CheckError);
  EXPECT_NE(CheckMessage([] { SAIC_CHECK_LT(4, 4); }).find("4 < 4 (4 vs 4)"), std::string::npos);
}

TEST(CheckTest, OperandsAreEvaluatedOnce) {
  int a = 0, b = 10;
  SAIC_CHECK_LT(a++, b--);
  EXPECT_EQ(a, 1);
  EXPECT_EQ(b, 9);
  EXPECT_THROW(SAIC_CHECK_EQ(a++, b--), CheckError);
  EXPECT_EQ(a, 2);
  EXPECT_EQ(b, 8);
}

// A check is one statement: it fits an unbraced if/else.
TEST(CheckTest, ACheckIsOneStatement) {
  int branch = 0;
  for (bool c : {true, false}) {
    if (c)
      SAIC_CHECK_EQ(branch, 0);
    else
      SAIC_CHECK(branch == 0);
  }
  EXPECT_EQ(branch, 0);
}

TEST(CheckTest, InputErrorIsNotACheckError) {
  auto input = [] { throw InputError("config.pbtxt:3: field: bad"); };
  EXPECT_THROW(input(), InputError);
  bool caught_as_check = false;
  try {
    try {
      input();
    } catch (const CheckError&) {
      caught_as_check = true;
    }
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "config.pbtxt:3: field: bad");
  }
  EXPECT_FALSE(caught_as_check);
}

TEST(CheckTest, ShownKeepsAnOutsideStringOnOneReadableLine) {
  EXPECT_EQ(Shown("saic"), "'saic'");
  EXPECT_EQ(Shown(""), "''");
  EXPECT_EQ(Shown(std::string("a\nb\0c\xff'\\", 8)), "'a\\x0ab\\x00c\\xff\\x27\\x5c'");
  const std::string shown = Shown(std::string(100, 'x'));
  EXPECT_EQ(shown, "'" + std::string(64, 'x') + "'...");
}

}  // namespace
}  // namespace saic
