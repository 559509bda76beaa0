// The scheme table (saic/scheme.h): one row per scheme, in the IDL's order, named once.
#include "saic/scheme.h"

#include <gtest/gtest.h>

#include <set>
#include <string_view>

namespace saic {
namespace {

TEST(Schemes, OneRowEachNamedOnceAndParsedBack) {
  ASSERT_EQ(kSchemes.size(), kAllSchemes.size());
  std::set<std::string_view> names, keys;
  for (std::size_t i = 0; i < kSchemes.size(); ++i) {
    const SchemeInfo& info = kSchemes[i];
    EXPECT_EQ(static_cast<std::size_t>(info.scheme), i) << "the table is in the enum's order";
    EXPECT_EQ(kAllSchemes[i], info.scheme);
    EXPECT_EQ(&InfoOf(info.scheme), &info);
    EXPECT_EQ(ParseScheme(info.name), info.scheme);
    EXPECT_TRUE(names.insert(info.name).second) << info.name;
    EXPECT_TRUE(keys.insert(info.stream_key).second) << info.stream_key;
    EXPECT_FALSE(info.about.empty());
  }
  EXPECT_FALSE(ParseScheme("fullinfo"));
  EXPECT_FALSE(ParseScheme(""));
  EXPECT_EQ(SchemeNames(), "centralized, saic, cic, nocomm, pac, full_information");
  EXPECT_TRUE(UsesBits(Scheme::kSaic) && UsesBits(Scheme::kCic) && UsesBits(Scheme::kPac));
  EXPECT_FALSE(UsesBits(Scheme::kCentralized) || UsesBits(Scheme::kNoComm) ||
               UsesBits(Scheme::kFullInformation));
}

}  // namespace
}  // namespace saic
