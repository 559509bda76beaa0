// The table of a run's random streams (saic/streams.h): the values every result depends on.
#include "saic/streams.h"

#include <gtest/gtest.h>

#include "saic/plan.h"

namespace saic {
namespace {

TEST(Streams, TheValuesEveryResultDependsOnStayAsTheyAre) {
  // FNV-1a of the fixed stream names; a change here changes every published number.
  EXPECT_EQ(kPurposeCentralized, 0xa4cb121f9ce4c4c0ULL);
  EXPECT_EQ(kPurposeFullInformation, 0x926838ac22073e79ULL);
  EXPECT_EQ(kPurposeGreedyExecution, 0xe3bf3e647ff39f3fULL);
  EXPECT_EQ(kPurposePlanner, 0x49d79a1bf9d039c3ULL);
  EXPECT_EQ(DecentralizedPhase(Scheme::kSaic, 1).purpose, 0x512cc389a47a1f33ULL);
  EXPECT_EQ(DecentralizedPhase(Scheme::kSaic, 2).purpose, 0x512cc489a47a20e6ULL);
  EXPECT_EQ(DecentralizedPhase(Scheme::kCic, 3).purpose, 0x9fdf4f01b4a14c88ULL);
  EXPECT_EQ(DecentralizedPhase(Scheme::kPac, 1).purpose, 0x744bc6596f3f7961ULL);
  EXPECT_EQ(DecentralizedPhase(Scheme::kNoComm, 4).purpose, 0x5dec929835d7f34aULL);
  EXPECT_EQ(CentralizedPhase().purpose, kPurposeCentralized);
  EXPECT_EQ(FullInformationPhase().purpose, kPurposeFullInformation);
  EXPECT_EQ(kRoleEnvironment, 0u);
  EXPECT_EQ(kRoleLearner, 1u);
  EXPECT_EQ(kRoleChannel, 100u);
  EXPECT_EQ(kRoleExtract, 200u);
}

}  // namespace
}  // namespace saic
