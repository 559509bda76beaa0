// The communication schemes (rendezvous-spec.md section 3, and ours) as one table: what each is
// called, whether its policy depends on the code width B, where its codebooks come from and
// which phase's policy it reports. The plan of a run (plan.h) is made from this table; saic-lab
// and the coordinator read it and nothing else to know what a scheme needs.
//
// Adding a scheme: a row here, its codebook maker (Experiment::Codebooks, experiment.cc) and its
// value in the IDL's Scheme enum (idl/saic_topics.idl, in this table's order).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace saic {

// In the order of the IDL's Scheme enum.
enum class Scheme { kCentralized, kSaic, kCic, kNoComm, kPac, kFullInformation };

// Where a scheme's codebooks come from.
enum class CodebookSource {
  kNone,             // none: the centralized learner acts on the joint state
  kTask,             // from the task alone, without any phase (nocomm's one code, the cell)
  kCentralizedQ,     // from the centralized solution: the learned Q, or Q* (q_source EXACT)
  kFullInformation,  // from the full-information phase's tail visits (CIC's Lloyd-Max)
};

// Which phase's greedy policy a scheme reports.
enum class ResultPhase { kCentralized, kFullInformation, kDecentralized };

struct SchemeInfo {
  Scheme scheme;
  std::string_view name;        // on command lines, in files and logs
  std::string_view stream_key;  // names its decentralized phase's streams (streams.h): fixed
  bool uses_bits;               // its policy depends on the width B (a phase per width)
  CodebookSource codebooks;
  ResultPhase result;
  std::string_view about;  // one line for help texts
};

inline constexpr auto kSchemes = std::to_array<SchemeInfo>({
    {Scheme::kCentralized, "centralized", "centralized", false, CodebookSource::kNone,
     ResultPhase::kCentralized, "one learner over the joint state (the upper bound)"},
    {Scheme::kSaic, "saic", "saic", true, CodebookSource::kCentralizedQ,
     ResultPhase::kDecentralized, "the paper's k-median of V*(o) (eq. 14)"},
    {Scheme::kCic, "cic", "cic", true, CodebookSource::kFullInformation,
     ResultPhase::kDecentralized, "the paper's Lloyd-Max quantizer of the cell index"},
    {Scheme::kNoComm, "nocomm", "nocomm", false, CodebookSource::kTask, ResultPhase::kDecentralized,
     "no messages"},
    {Scheme::kPac, "pac", "pac", true, CodebookSource::kCentralizedQ, ResultPhase::kDecentralized,
     "ours: partner-action classes from the centralized Q"},
    {Scheme::kFullInformation, "full_information", "full_information", false, CodebookSource::kTask,
     ResultPhase::kFullInformation, "independent learners that see the partner's cell"},
});

// The schemes in the table's order.
inline constexpr auto kAllSchemes = [] {
  std::array<Scheme, kSchemes.size()> out{};
  for (std::size_t i = 0; i < kSchemes.size(); ++i) out[i] = kSchemes[i].scheme;
  return out;
}();

const SchemeInfo& InfoOf(Scheme s);
std::string SchemeName(Scheme s);
std::optional<Scheme> ParseScheme(std::string_view name);
// Schemes whose policy depends on the bit width B (the others run once per seed).
inline bool UsesBits(Scheme s) { return InfoOf(s).uses_bits; }
// "centralized, saic, cic, nocomm, pac, full_information" (help texts, error messages).
std::string SchemeNames();

}  // namespace saic
