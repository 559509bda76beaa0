// The table of a run's random streams. Every random draw of a run comes from
// Rng::Stream(seed, purpose, role, lane) (rng.h), so these values are part of every result: the
// same seed gives the same numbers in saic-lab and over DDS only while they stay as they are.
// They are written out here once; never change one (tests/core/plan_test.cc pins them).
//
// purpose: which phase (or which tool) draws. A phase's purpose is the FNV-1a hash (HashName)
// of its stream name. The names are fixed strings, not the names shown to users, so that
// renaming a scheme or a phase changes no result:
//   the centralized phase          "centralized"
//   the full-information phase     "full_information"
//   a decentralized phase          "<scheme key>/b<B>" for a scheme whose policy depends on B
//                                  ("saic/b2", "cic/b1", "pac/b3"), "<scheme key>" otherwise
//                                  ("nocomm"); the scheme keys are in scheme.h
//   greedy execution               "evaluation"
//   the codebook planner           "planner" (ceilings.h)
// role: which consumer inside a phase draws; the lane (or 0) is the last key.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "saic/rng.h"

namespace saic {

inline constexpr std::uint64_t kPurposeCentralized = HashName("centralized");
inline constexpr std::uint64_t kPurposeFullInformation = HashName("full_information");
inline constexpr std::uint64_t kPurposeGreedyExecution = HashName("evaluation");
inline constexpr std::uint64_t kPurposePlanner = HashName("planner");
// A decentralized phase of the scheme whose stream key is `key`, at width `bits` (0: a scheme
// whose policy does not depend on B).
inline std::uint64_t DecentralizedPurpose(std::string_view key, int bits) {
  return bits > 0 ? HashName(std::string(key) + "/b" + std::to_string(bits)) : HashName(key);
}

// Roles inside one phase.
inline constexpr std::uint64_t kRoleEnvironment = 0;  // per lane: starts
inline constexpr std::uint64_t kRoleLearner = 1;      // + agent index (0: the centralized one)
inline constexpr std::uint64_t kRoleChannel = 100;    // + sender agent index, per lane
inline constexpr std::uint64_t kRoleExtract = 200;    // + agent index: greedy policy extraction
inline constexpr std::uint64_t kRoleSlip = 300;       // + agent index, per lane: moves that slip

}  // namespace saic
