// Shared helpers of the parameterized core tests: a task by grid and goal, and readable test
// names ("N8Goal22") in ctest's listing.
#pragma once

#include <gtest/gtest.h>

#include <ostream>
#include <string>

#include "saic/environment.h"

namespace saic::test_util {

struct GridCase {
  int grid;
  int goal;  // 1-based
  int bits = 0;
};

inline EnvironmentParams Params(int grid, int goal) {
  EnvironmentParams p;
  p.grid = grid;
  p.goal = goal;
  return p;
}

inline void PrintTo(const GridCase& c, std::ostream* os) {
  *os << "grid=" << c.grid << " goal=" << c.goal;
  if (c.bits > 0) *os << " bits=" << c.bits;
}

inline std::string CaseName(const ::testing::TestParamInfo<GridCase>& info) {
  // Built by appending: GCC 12 warns (-Wrestrict, a false positive) on "N" + std::string.
  std::string name("N");
  name.append(std::to_string(info.param.grid)).append("Goal");
  name.append(std::to_string(info.param.goal));
  if (info.param.bits > 0) name.append("B").append(std::to_string(info.param.bits));
  return name;
}

}  // namespace saic::test_util
