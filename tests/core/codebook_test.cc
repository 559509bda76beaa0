// Tests of codebooks (core/include/saic/codebook.h): the special codebooks, their validation,
// the ASCII map and CeilLog2. The builders of the schemes' codebooks are experiment.h's
// (tests/core/experiment_test.cc).
#include "saic/codebook.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/grid_cases.h"
#include "saic/check.h"
#include "saic/environment.h"

namespace saic {
namespace {

using test_util::Params;

TEST(CodebookTest, CeilLog2) {
  EXPECT_EQ(CeilLog2(1), 0);
  EXPECT_EQ(CeilLog2(2), 1);
  EXPECT_EQ(CeilLog2(3), 2);
  EXPECT_EQ(CeilLog2(4), 2);
  EXPECT_EQ(CeilLog2(63), 6);
  EXPECT_EQ(CeilLog2(64), 6);
  EXPECT_EQ(CeilLog2(65), 7);
}

TEST(CodebookTest, SpecialCodebooks) {
  const Rendezvous env{EnvironmentParams{}};
  const Codebook full = FullInformationCodebook(env);
  EXPECT_EQ(full.bits, 6);
  EXPECT_EQ(full.num_codes(), 64);
  for (int c = 0; c < 64; ++c) EXPECT_EQ(full.Encode(c), c);
  EXPECT_EQ(full.NumUsed(), 64);
  const Codebook none = NoCommunicationCodebook(env);
  EXPECT_EQ(none.bits, 0);
  EXPECT_EQ(none.num_codes(), 1);
  EXPECT_EQ(none.NumUsed(), 1);
  for (int c = 0; c < 64; ++c) EXPECT_EQ(none.Encode(c), 0);
  const Rendezvous small(Params(3, 5));
  EXPECT_EQ(FullInformationCodebook(small).bits, 4);  // 9 cells
}

TEST(CodebookTest, ValidateRejectsBadCodebooks) {
  const Rendezvous env(Params(3, 5));
  Codebook cb{1, std::vector<int>(9, 0)};
  EXPECT_NO_THROW(Validate(cb, env));
  Codebook wrong_size{1, std::vector<int>(8, 0)};
  EXPECT_THROW(Validate(wrong_size, env), InputError);
  Codebook too_big = cb;
  too_big.code[4] = 2;
  EXPECT_THROW(Validate(too_big, env), InputError);
  Codebook negative = cb;
  negative.code[0] = -1;
  EXPECT_THROW(Validate(negative, env), InputError);
  Codebook bad_bits{-1, std::vector<int>(9, 0)};
  EXPECT_THROW(Validate(bad_bits, env), InputError);
  Codebook too_many_bits{17, std::vector<int>(9, 0)};
  EXPECT_THROW(Validate(too_many_bits, env), InputError);
}

TEST(CodebookTest, MapShowsTheGoalAndCodesTopRowFirst) {
  const Rendezvous env(Params(3, 5));
  Codebook cb{2, {0, 1, 2, 3, 0, 1, 2, 3, 3}};
  const std::string map = CodebookMap(env, cb);
  EXPECT_EQ(map,
            " 3 | 2 3 3\n"
            " 2 | 3 G 1\n"
            " 1 | 0 1 2\n"
            "   +------\n"
            "     1 2 3\n");
}

}  // namespace
}  // namespace saic
